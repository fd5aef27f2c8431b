"""A seeded mutator over nhplan's own input files, and the harness that runs nhplan on
each mutant and checks what a user may rely on (issue 14):

* exit code 2 with one line ``nhplan: error: ...`` naming what is wrong, or
* exit code 0 with a verified plan (result.json says success, its verified error within
  the tolerance), or exit code 1 with a planner failure (a status, no plan passed off), or
  for ``check``/``models`` their verdicts;
* never a traceback or internal error (exit 3), never a run over the time limit, never a
  file created or changed outside ``--out``.

Each case is a small tree (problems/, configs/, results/) with one file mutated by one to
three operations: a value replaced by a hostile one (huge or non-finite numbers, formulas
that overflow, deep nesting, long strings, control and zero-width characters, paths of
devices and system files, code), a key deleted or added, a type changed, bytes flipped,
the text truncated or re-encoded, YAML alias bombs.  Cases run in forked children
(``python -m workbench``-equivalent: :func:`workbench.cli.main` in-process), killed at the
time limit; some also as real command-line processes.  ``nhplan bench-fuzz`` runs many;
``tests/test_fuzz.py`` runs a few hundred in CI.
"""

from __future__ import annotations

import io
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path

import yaml

from ..inputs.reading import parse_yaml

HOSTILE = [
    None, True, False, 0, -1, 1, 2.5, -0.0, 1e308, "1e400", 1e-320, "10**80", "9" * 400,
    "nan", "inf", "-inf", ".nan", "pi/0", "sqrt(-1)", "log(0)", "x" * 100_000,
    "\x1b[31mred\x1b[0m", "a\u200bb", "\u202egoal", "", [], {}, [1, 2, 3], {"a": 1},
    [[1]], "(" * 300 + "1" + ")" * 300, 10 ** 18, 2 ** 63, -10 ** 6, 20001,
    "__import__('os').system('true')", "open('/etc/passwd').read()", "/etc/passwd",
    "../../../../etc/passwd", "/dev/zero", "1" + "+1" * 3000, "lji", "ipopt", "unicycle",
    {"constant": [1e300, 1e300]}, {"result": "/dev/zero"}, {"result": "nowhere.json"},
    {"output_file": "x.txt"}, {"option_file_name": "/etc/passwd"}, {"max_iter": -1},
    "pi", "2*pi", [0, 0, 0], [0.1, 0.2, 0.3, 0.4], "\x00", "line\nbreak", "é✓", 1e6, -1e-9,
]
TEXT_OPERATIONS = ("flip", "truncate", "encode", "alias_bomb", "self_alias", "duplicate_line",
                   "control_key", "tab")
MESSAGE_LIMIT = 700


@dataclass
class Case:
    index: int
    kind: str
    target: str                     # the mutated file, relative to the case tree
    mutations: list
    files: dict                     # relative path -> bytes
    argv: list

    def describe(self) -> str:
        return f"case {self.index} ({self.kind}: {self.target}; {'; '.join(self.mutations)})"


@dataclass
class Outcome:
    case: Case
    verdict: str                    # verified, planner_failure, clean_error, accepted, or a defect
    seconds: float
    returncode: object
    stderr: str = ""
    defect: str = ""

    @property
    def is_defect(self) -> bool:
        return bool(self.defect)


@dataclass
class Corpus:
    """The files cases are made of: the repository's problems and configs, the library's
    model and equivalence files, and one result file made at start."""
    root: Path
    problems: list = field(default_factory=list)
    configs: dict = field(default_factory=dict)
    models: list = field(default_factory=list)
    equivalences: list = field(default_factory=list)
    result: bytes = b""

    @classmethod
    def load(cls, root: str | Path) -> "Corpus":
        from ..models import LIBRARY
        root = Path(root)
        problems = sorted(p for p in (root / "problems").rglob("*.yaml") if "sweeps" not in p.parts)
        if not problems:
            from ..inputs.errors import InputError
            raise InputError(f"--root: {root} has no problems/*.yaml; run from a checkout of nhplan")
        configs = {str(p.relative_to(root)): p.read_bytes() for p in (root / "configs").rglob("*")
                   if p.is_file()}
        corpus = cls(root, problems, configs, sorted(LIBRARY.glob("*.yaml")),
                     sorted((LIBRARY.parent / "equivalences").glob("*.yaml")))
        corpus.result = _a_result(root)
        return corpus


def _a_result(root: Path) -> bytes:
    """result.json of the sinusoid's plan of the paper's task (a warm start to mutate)."""
    from ..solve import load_problem
    from ..results import result_dict
    from ..solve import solve
    result = solve(load_problem(root / "problems" / "src_paper.yaml"), "sinusoid")
    return json.dumps(result_dict(result), indent=1).encode()


# -- mutations -------------------------------------------------------------------------
def _paths(data, prefix=()):
    """Every key path of a parsed YAML document."""
    out = [prefix]
    if isinstance(data, dict):
        for k, v in data.items():
            out += _paths(v, prefix + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out += _paths(v, prefix + (i,))
    return out


def _get(data, path):
    for k in path:
        data = data[k]
    return data


def structured(rng: random.Random, data):
    """One change of a parsed document; returns (data, description)."""
    paths = [p for p in _paths(data) if p]
    if not paths or not isinstance(data, (dict, list)):
        return rng.choice(HOSTILE), "the whole document replaced"
    path = rng.choice(paths)
    parent, key = _get(data, path[:-1]), path[-1]
    where = ".".join(map(str, path))
    op = rng.choice(("value", "value", "value", "delete", "add", "wrap", "type"))
    if op == "value":
        value = rng.choice(HOSTILE)
        parent[key] = value
        return data, f"{where} = {str(value)[:40]!r}"
    if op == "delete":
        del parent[key]
        return data, f"{where} deleted"
    if op == "add" and isinstance(parent, dict):
        name = rng.choice(["extra", "N", "tol", "tolerance", "\x1b[2Jkey", "ke\u200by", "Model",
                           "solver", "x" * 300, "parameters"])
        parent[name] = rng.choice(HOSTILE)
        return data, f"{where[:60]}: key {name[:20]!r} added"
    if op == "wrap":
        parent[key] = [parent[key]] if rng.random() < 0.5 else {"value": parent[key]}
        return data, f"{where} wrapped"
    value = parent[key]
    parent[key] = str(value) if not isinstance(value, str) else len(value)
    return data, f"{where} type changed"


def textual(rng: random.Random, text: bytes):
    op = rng.choice(TEXT_OPERATIONS)
    if op == "flip" and text:
        data = bytearray(text)
        for _ in range(rng.randint(1, 5)):
            data[rng.randrange(len(data))] = rng.randrange(256)
        return bytes(data), "bytes flipped"
    if op == "truncate" and text:
        return text[:rng.randrange(len(text))], "truncated"
    if op == "encode":
        encoding = rng.choice(["utf-16", "utf-32", "cp1252", "latin-1"])
        return ("# é\n" + text.decode("utf-8", "replace")).encode(encoding, "replace"), \
            f"encoded as {encoding}"
    if op == "alias_bomb":
        bomb = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
            f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
            for p, c in zip("abcdefgh", "bcdefghi"))
        return bomb.encode() + text, "alias bomb"
    if op == "self_alias":
        return b"loop: &loop [*loop]\n" + text, "self-referencing alias"
    if op == "duplicate_line" and text.strip():
        lines = text.splitlines(keepends=True)
        i = rng.randrange(len(lines))
        return b"".join(lines[:i + 1] + [lines[i]] + lines[i + 1:]), "a line duplicated"
    if op == "control_key":
        return b"\x1b]0;title\x07key\x1b[31m: 1\n" + text, "control characters in a key"
    return text.replace(b"  ", b"\t", 1), "a tab for indentation"


def mutate(rng: random.Random, original: bytes, json_file: bool = False):
    """One to three mutations of a file's bytes; returns (bytes, descriptions)."""
    done, data = [], original
    for _ in range(rng.randint(1, 3)):
        if rng.random() < 0.65:
            try:
                doc = json.loads(data) if json_file else parse_yaml(data.decode(), "mutant")
                json.dumps(doc, default=str)      # not recursive (a self-alias), not too deep
            except Exception:                     # noqa: BLE001 - already broken: mutate text
                doc = None
            if doc is not None:
                doc, what = structured(rng, doc)
                try:
                    data = (json.dumps(doc) if json_file else
                            yaml.safe_dump(doc, allow_unicode=True, sort_keys=False)).encode()
                    done.append(what)
                    continue
                except (ValueError, TypeError, yaml.YAMLError):
                    pass
        data, what = textual(rng, data)
        done.append(what)
    return data, done


def make_case(corpus: Corpus, seed: int, index: int) -> Case:
    """The case ``index`` of the run seeded ``seed`` (reproducible from the two)."""
    rng = random.Random(f"{seed}:{index}")
    files = dict(corpus.configs)
    kind = rng.choices(["problem", "settings", "model", "equivalence", "result"],
                       [60, 12, 10, 8, 10])[0]
    out = ["--out", "out"]
    if kind == "problem":
        path = rng.choice(corpus.problems)
        target = str(path.relative_to(corpus.root))
        files[target], mutations = mutate(rng, path.read_bytes())
        argv = ["solve", target, *out, "--quiet"]
        if rng.random() < 0.3:
            argv += ["--solver", rng.choice(["ipopt", "lji", "lji_energy", "sinusoid"])]
    elif kind == "settings":
        target = rng.choice(["configs/ipopt.yaml", "configs/lji.yaml"])
        files[target], mutations = mutate(rng, corpus.configs[target])
        files["problems/src_paper.yaml"] = (corpus.root / "problems/src_paper.yaml").read_bytes()
        argv = ["solve", "problems/src_paper.yaml", *out, "--quiet", "--solver",
                "ipopt" if "ipopt" in target else "lji"]
    elif kind == "model":
        path = rng.choice(corpus.models)
        target = f"configs/models/{path.name}"
        files[target], mutations = mutate(rng, path.read_bytes())
        if rng.random() < 0.5:
            argv = ["models", target]
        else:
            files["problems/m.yaml"] = _task_for(corpus, path, target)
            argv = ["solve", "problems/m.yaml", *out, "--quiet"]
    elif kind == "equivalence":
        path = rng.choice(corpus.equivalences)
        target = f"equivalences/{path.name}"
        files[target], mutations = mutate(rng, path.read_bytes())
        argv = ["check", target]
    else:
        target = "results/r.json"
        files[target], mutations = mutate(rng, corpus.result, json_file=True)
        warm = yaml.safe_load((corpus.root / "problems/src_paper.yaml").read_text())
        warm["initial_control"] = {"result": "../results/r.json"}
        files["problems/warm.yaml"] = yaml.safe_dump(warm).encode()
        argv = ["solve", "problems/warm.yaml", *out, "--quiet", "--solver",
                rng.choice(["lji", "ipopt"])]
    return Case(index, kind, target, mutations, files, argv)


def _task_for(corpus: Corpus, model_path: Path, target: str) -> bytes:
    """A problem on the model file ``target``: the library problem of that model, if any."""
    for p in corpus.problems:
        try:
            data = yaml.safe_load(p.read_text())
        except yaml.YAMLError:
            continue
        model = data.get("model")
        name = model if isinstance(model, str) else (model or {}).get("name")
        if name == model_path.stem:
            data["model"] = {"file": f"../{target}"}
            for key in ("solver", "planner_settings"):
                data.pop(key, None)
            data["solver"] = "ipopt"
            return yaml.safe_dump(data).encode()
    return (f"model: {{file: ../{target}}}\nhorizon: 5\nstart: [0, 0, 0]\ngoal: [0.1, 0.1, 0.1]\n"
            f"solver: ipopt\n").encode()


# -- running -----------------------------------------------------------------------------
def _snapshot(folder: Path) -> dict:
    out = {}
    for p in folder.rglob("*"):
        rel = p.relative_to(folder)
        if rel.parts and rel.parts[0] == "out":
            continue
        try:
            info = p.lstat()
        except OSError:
            continue
        out[str(rel)] = (info.st_size, info.st_mtime_ns)
    return out


MEMORY_LIMIT = 3 * 2 ** 30
"""Address space of a case (a memory bomb then fails with MemoryError, a finding, instead of
exhausting the machine)."""


def _limit_memory() -> None:
    import resource
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


def _child(main, argv, folder, conn) -> None:
    _limit_memory()
    os.chdir(folder)
    out, err = io.StringIO(), io.StringIO()
    try:
        with redirect_stdout(out), redirect_stderr(err):
            rc = main(argv)
    except SystemExit as exc:
        rc = exc.code
    except BaseException as exc:                 # noqa: BLE001 - a traceback is the finding
        rc = f"exception {type(exc).__name__}: {str(exc)[:200]}"
    conn.send((rc, out.getvalue()[-20000:], err.getvalue()[-20000:]))
    conn.close()
    os._exit(0)                        # no atexit handlers of the parent in the child


class _Running:
    """One case in flight: its folder, and a forked child or a real process."""

    def __init__(self, case: Case, cli: bool, time_limit: float, main):
        self.case, self.cli = case, cli
        self.folder = Path(tempfile.mkdtemp(prefix="nhplan-fuzz-"))
        for rel, data in case.files.items():
            (self.folder / rel).parent.mkdir(parents=True, exist_ok=True)
            (self.folder / rel).write_bytes(data)
        self.before = _snapshot(self.folder)
        self.t0 = time.perf_counter()
        self.deadline = self.t0 + time_limit
        if cli:
            self.logs = tempfile.TemporaryDirectory(prefix="nhplan-fuzz-logs-")
            self.out = open(Path(self.logs.name) / "out", "w+")
            self.err = open(Path(self.logs.name) / "err", "w+")
            self.proc = subprocess.Popen([sys.executable, "-m", "workbench", *case.argv],
                                         cwd=self.folder, stdout=self.out, stderr=self.err,
                                         preexec_fn=_limit_memory)
        else:
            ctx = get_context("fork")
            self.conn, send = ctx.Pipe(duplex=False)
            self.proc = ctx.Process(target=_child, args=(main, case.argv, self.folder, send),
                                    daemon=True)
            self.proc.start()
            send.close()

    def done(self) -> bool:
        if time.perf_counter() > self.deadline:
            return True
        return self.proc.poll() is not None if self.cli else (
            self.conn.poll() or not self.proc.is_alive())

    def finish(self) -> Outcome:
        seconds = time.perf_counter() - self.t0
        timed_out = time.perf_counter() > self.deadline
        try:
            if self.cli:
                if timed_out:
                    self.proc.kill()
                rc = "timeout" if timed_out else self.proc.wait()
                self.out.seek(0), self.err.seek(0)
                stdout, stderr = self.out.read()[-20000:], self.err.read()[-20000:]
                self.out.close(), self.err.close(), self.logs.cleanup()
            else:
                if self.conn.poll():
                    try:
                        rc, stdout, stderr = self.conn.recv()
                    except EOFError:
                        rc, stdout, stderr = f"died ({self.proc.exitcode})", "", ""
                elif timed_out:
                    rc, stdout, stderr = "timeout", "", ""
                else:
                    rc, stdout, stderr = f"died ({self.proc.exitcode})", "", ""
                self.proc.kill()
                self.proc.join(5)
            return _judge(self.case, rc, stdout, stderr, seconds, self.folder, self.before)
        finally:
            shutil.rmtree(self.folder, ignore_errors=True)


def _judge(case, rc, stdout, stderr, seconds, folder, before) -> Outcome:
    def outcome(verdict, defect=""):
        return Outcome(case, verdict, seconds, rc, stderr[-600:], defect)
    after = _snapshot(folder)
    touched = sorted(k for k in after if before.get(k) != after[k])
    if touched:
        return outcome("defect", f"wrote outside --out: {', '.join(touched)[:200]}")
    if rc == "timeout":
        return outcome("defect", f"no answer within the time limit ({seconds:.0f} s)")
    if isinstance(rc, str) or rc not in (0, 1, 2):
        return outcome("defect", f"exit {rc}: {stderr.strip()[-300:]}")
    if "Traceback" in stderr:
        return outcome("defect", "a traceback on stderr")
    if rc == 2:
        lines = stderr.strip().splitlines()
        if len(lines) != 1 or not lines[0].startswith("nhplan: error: "):
            return outcome("defect", f"an error of {len(lines)} lines: {stderr[:200]!r}")
        if len(lines[0]) > MESSAGE_LIMIT or any(ord(c) < 32 or c == "\x7f" for c in lines[0]):
            return outcome("defect", f"an error line of {len(lines[0])} characters or with "
                                     f"control characters: {lines[0][:120]!r}")
        return outcome("clean_error")
    if case.argv[0] != "solve":
        return outcome("accepted" if rc == 0 else "refuted")
    result = folder / "out" / "result.json"
    if not result.is_file():
        return outcome("defect", f"exit {rc} without out/result.json")
    data = json.loads(result.read_text())
    err, tol = data["metrics"]["verified_endpoint_error"], data["metrics"]["tolerance"]
    if rc == 0:
        if not (data["success"] and err is not None and err <= tol):
            return outcome("defect", "exit 0 without a verified plan")
        return outcome("verified")
    if data["success"]:
        return outcome("defect", "exit 1 with a successful result")
    return outcome("planner_failure")


def run(corpus: Corpus, cases: int, seed: int = 0, jobs: int = 2, cli_cases: int = 0,
        time_limit: float = 60.0, progress=None, *, main) -> list[Outcome]:
    """``cases`` in-process cases and ``cli_cases`` real processes, ``jobs`` at a time (one
    thread: children are forked from a process that runs nothing else meanwhile).

    ``main`` is the command line's entry point (argv -> exit code), run in the forked child
    of each in-process case; the command line passes its own, so that this module does not
    import the layer above it."""
    todo = [(make_case(corpus, seed, i), False) for i in range(cases)]
    todo += [(make_case(corpus, seed, cases + i), True) for i in range(cli_cases)]
    todo.reverse()
    running, outcomes = [], []
    while todo or running:
        while todo and len(running) < jobs:
            case, cli = todo.pop()
            running.append(_Running(case, cli, time_limit, main))
        finished = [r for r in running if r.done()]
        if not finished:
            time.sleep(0.005)
            continue
        for r in finished:
            running.remove(r)
            outcomes.append(r.finish())
            if progress:
                progress(outcomes[-1])
    return sorted(outcomes, key=lambda o: o.case.index)


def summary(outcomes: list[Outcome], slow: float = 5.0) -> dict:
    counts = {}
    for o in outcomes:
        counts[o.verdict] = counts.get(o.verdict, 0) + 1
    times = sorted(o.seconds for o in outcomes)
    return {"cases": len(outcomes), "counts": counts,
            "defects": [o for o in outcomes if o.is_defect],
            "slow": sum(t > slow for t in times),
            "median_seconds": times[len(times) // 2] if times else 0.0,
            "max_seconds": times[-1] if times else 0.0}
