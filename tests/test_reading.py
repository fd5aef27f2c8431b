"""The YAML reader gives the same values and the same errors on libyaml's parser as on
PyYAML's pure-Python one (it uses libyaml's where PyYAML has it, for speed)."""

from pathlib import Path

import pytest
import yaml

from workbench.inputs import reading
from workbench.inputs.errors import ProblemError
from workbench.inputs.reading import MAX_ALIASES, parse_yaml

ROOT = Path(__file__).resolve().parents[1]
FILES = sorted(p for folder in ("problems", "configs", "workbench/library")
               for p in (ROOT / folder).rglob("*.yaml"))

HOSTILE = {
    "self reference": "a: &d [*d]\n",
    "self reference in a mapping": "a: &d {b: *d}\n",
    "too many aliases": "a: &a 1\n" + "".join(f"b{i}: *a\n" for i in range(MAX_ALIASES + 1)),
    "just enough aliases": "a: &a 1\n" + "".join(f"b{i}: *a\n" for i in range(MAX_ALIASES)),
    "billion laughs": "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]\n" for i in range(1, 10)),
    "duplicate key": "horizon: 10\nmodel: m\nhorizon: 20\n",
    "a key that is a list": "? [1, 2]\n: 3\n",
    "merge keys": "base: &b {N: 10, M: 2}\nrun: {<<: *b, N: 20}\n",
    "a control character": "a: b\x07\n",
    "a Python tag": "a: !!python/object/apply:os.system [ls]\n",
    "an undefined alias": "a: *nowhere\n",
    "bad indentation": "a:\n  b: 1\n c: 2\n",
}


def _read(text: str, parser: type):
    loader = reading._safe_loader(parser)
    saved, reading._Loader = reading._Loader, loader
    try:
        return parse_yaml(text, "file.yaml")
    except ProblemError as exc:
        return ("error", str(exc))
    finally:
        reading._Loader = saved


@pytest.mark.parametrize("case", sorted(HOSTILE))
def test_both_parsers_refuse_and_accept_alike(case):
    pure, fast = _read(HOSTILE[case], yaml.SafeLoader), _read(HOSTILE[case], yaml.CSafeLoader)
    if _syntax_error(pure) or _syntax_error(fast):   # the parsers' own words differ
        assert _syntax_error(pure)[0] == _syntax_error(fast)[0]
    else:
        assert pure == fast


def _syntax_error(outcome):
    """(where, words) of a parser's own complaint; None for a value or nhplan's checks."""
    if not (isinstance(outcome, tuple) and outcome[0] == "error"):
        return None
    text = outcome[1].removeprefix("file.yaml: not valid YAML")
    where, _, words = text.partition(": ")
    ours = ("an alias", "more than", "the file expands", "duplicate key", "a mapping key")
    return None if words.startswith(ours) else (where, words)


def test_both_parsers_read_every_shipped_file_alike():
    assert len(FILES) > 50
    for path in FILES:
        text = path.read_text()
        assert _read(text, yaml.SafeLoader) == _read(text, yaml.CSafeLoader), path


def test_the_alias_checks_name_what_to_do():
    for case, needle in (("self reference", "refers to a value that contains it"),
                         ("too many aliases", f"more than {MAX_ALIASES} aliases"),
                         ("billion laughs", "expands to more than"),
                         ("duplicate key", "duplicate key 'horizon' on lines 1 and 3")):
        with pytest.raises(ProblemError, match=needle):
            parse_yaml(HOSTILE[case], "file.yaml")
    assert parse_yaml(HOSTILE["merge keys"], "f")["run"] == {"N": 20, "M": 2}
