"""Hostile input gets one line, promptly: encodings, special files, YAML bombs, duplicate
keys, huge formulas, broken result files (classes found by the fuzz run of issue 14)."""

import json
import os
import threading

import pytest

from workbench import load_problem, load_result
from workbench.cli import main
from workbench.inputs.errors import ProblemError
from workbench.inputs.reading import MAX_ALIASES, MAX_BYTES

from conftest import paper_text

TASK = "model: unicycle\nhorizon: 10\nstart: [0, 0, 0]\ngoal: [1, 0.5, 0]\n"


def _one_line_error(path, message):
    with pytest.raises(ProblemError) as info:
        load_problem(path)
    text = str(info.value)
    assert message in text and "\n" not in text and len(text) < 1000, text


@pytest.mark.parametrize("encoding", ["utf-16", "utf-32", "cp1252"])
def test_a_file_that_is_not_utf8(tmp_path, encoding):
    path = tmp_path / "p.yaml"
    path.write_bytes(("# é\n" + TASK).encode(encoding))
    _one_line_error(path, "is not UTF-8 text")


def test_a_utf8_byte_order_mark_is_fine(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_bytes(b"\xef\xbb\xbf" + TASK.encode())
    assert load_problem(path).model.name == "unicycle"


def test_binary_garbage(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_bytes(bytes(range(256)) * 4)
    _one_line_error(path, str(path))


def test_a_fifo_does_not_hang(tmp_path):
    path = tmp_path / "pipe.yaml"
    os.mkfifo(path)
    done = []
    worker = threading.Thread(target=lambda: done.append(pytest.raises(ProblemError,
                                                                         load_problem, path)))
    worker.start()
    worker.join(5)
    assert done and "not a regular file" in str(done[0].value)


@pytest.mark.parametrize("path", ["/dev/zero", "/tmp"])
def test_devices_and_folders_are_refused(path):
    _one_line_error(path, "is not a regular file")


def test_a_huge_file_is_refused_before_reading(tmp_path):
    path = tmp_path / "big.yaml"
    with open(path, "wb") as fh:
        fh.truncate(MAX_BYTES + 1)                 # sparse: nothing is written or read
    _one_line_error(path, "input files are limited")


def test_a_nul_in_a_settings_path(write_problem):
    _one_line_error(write_problem(TASK + "solver: {name: ipopt, settings: \"a\\0b.yaml\"}\n"),
                    "cannot contain a NUL")


def test_billion_laughs_is_refused(write_problem):
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, 10)]
    _one_line_error(write_problem("\n".join(lines) + "\n" + TASK), "expands to more than")


def test_too_many_aliases(write_problem):
    lines = ["a: &a 1"] + [f"b{i}: *a" for i in range(MAX_ALIASES + 1)]
    _one_line_error(write_problem("\n".join(lines) + "\n" + TASK),
                    f"more than {MAX_ALIASES} aliases")


def test_a_self_referencing_alias(write_problem):
    _one_line_error(write_problem(TASK + "description: &d [*d]\n"), "refers to a value that "
                    "contains it")


def test_duplicate_keys_name_both_lines(write_problem):
    _one_line_error(write_problem(TASK + "horizon: 20\n"), "duplicate key 'horizon' on lines 2 and 5")


def test_a_million_character_formula(write_problem):
    _one_line_error(write_problem(TASK.replace("horizon: 10", "horizon: " + "1+" * 500000 + "1")),
                    "formulas are limited to")


@pytest.mark.parametrize("control, message", [
    (None, "no readable control"), ("x", "no readable control"), (3, "no readable control"),
    ({"kind": "piecewise_polynomial", "breakpoints": [0, float("nan"), 10],
      "coefficients": [[[0.1, 0.1]], [[0.1, 0.1]]]}, "breakpoints must be finite"),
    ({"kind": "piecewise_polynomial", "breakpoints": [0, 6, 4, 10],
      "coefficients": [[[0.1, 0.1]]] * 3}, "increase strictly"),
])
def test_warm_start_files_are_checked(write_problem, tmp_path, control, message):
    (tmp_path / "r.json").write_text(json.dumps({"control": control}))
    _one_line_error(write_problem(TASK + "initial_control: {result: r.json}\n"), message)


def test_deeply_nested_json(write_problem, tmp_path):
    (tmp_path / "r.json").write_text("[" * 100000 + "]" * 100000)
    _one_line_error(write_problem(TASK + "initial_control: {result: r.json}\n"), "nests too deeply")


def test_a_duplicate_key_in_a_result_file(tmp_path):
    path = tmp_path / "result.json"
    path.write_text('{"status": "solved", "status": "failed"}')
    with pytest.raises(ProblemError, match="duplicate key 'status'"):
        load_result(path)


def test_the_cli_gives_exit_2_and_one_line(tmp_path, capsys):
    path = tmp_path / "p.yaml"
    path.write_bytes(paper_text().encode("utf-16"))
    assert main(["solve", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("nhplan: error:") and err.count("\n") == 1


def test_ordinary_anchors_and_merge_keys_still_work(write_problem):
    pb = load_problem(write_problem(TASK + "solver: {name: ipopt, settings: &s {N: 50}}\n"
                                    "planner_settings: {lji: {<<: *s, degree: 2}}\n"))
    assert pb.settings["ipopt"] == {"N": 50} and pb.settings["lji"] == {"N": 50, "degree": 2}


@pytest.mark.parametrize("options, message", [
    ("{output_file: out.txt}", "file options are refused"),
    ("{option_file_name: /etc/passwd}", "file options are refused"),
    ("{tol: -1}", "ipopt.tol: IPOPT refuses -1"),
    ("{max_iter: -1}", "ipopt.max_iter: IPOPT refuses -1"),
    ("{TOL: 1.0e-8}", "No such IPOPT option: TOL"),
    ("{print_level: high}", "ipopt.print_level: IPOPT refuses 'high'"),
    ("{tol: 1.0e-9, max_iter: -5}", "ipopt.max_iter: IPOPT refuses -5"),
    ("{print_level: 2.5}", "expected a whole number"),
])
def test_ipopt_options_are_checked_at_load(write_problem, tmp_path, options, message):
    """Even in the settings of a planner that is not run; nothing is written."""
    _one_line_error(write_problem(TASK + f"solver: lji\nplanner_settings: {{ipopt: {{ipopt: "
                                         f"{options}}}}}\n"), message)
    assert not (tmp_path / "out.txt").exists() and not os.path.exists("out.txt")


@pytest.mark.parametrize("planner, setting, message", [
    ("lji", "{degree: 10}", "from 1 to 9 (CasADi's collocation nodes go up to 9)"),
    ("lji", "{N: 1000000000000}", "from 1 to 20000"),
    ("ipopt", "{M: 1000000000000000000}", "from 1 to 1000"),
    ("sinusoid", "{refinements: 1000000000}", "from 1 to 60"),
])
def test_size_settings_have_bounds(write_problem, planner, setting, message):
    _one_line_error(write_problem(TASK + f"solver: {{name: {planner}, settings: {setting}}}\n"),
                    message)


# -- classes the fuzz suite found after the reading layer (tests/test_fuzz.py) -----------------
@pytest.mark.parametrize("start", [f"[{'9' * 400}, 0, 0]", f"['{'9' * 400}', 0, 0]"])
def test_integers_of_many_digits_are_too_large_not_an_overflow(tmp_path, start):
    path = tmp_path / "p.yaml"
    path.write_text(TASK.replace("start: [0, 0, 0]", f"start: {start}"))
    _one_line_error(path, "too large")


def test_control_characters_in_a_settings_file(tmp_path):
    (tmp_path / "lji.yaml").write_bytes(b"\x1b]0;title\x07key: 1\nN: 10\n")
    path = tmp_path / "p.yaml"
    path.write_text(TASK + "solver: {name: lji, settings: lji.yaml}\n")
    _one_line_error(path, "not valid YAML")


def test_a_state_named_by_a_mapping_in_a_model_file(tmp_path):
    (tmp_path / "m.yaml").write_text("states: [x, {name: {a: 1}}]\ncontrols: [u]\n"
                                     "affine: {G: {u: [1, 0]}}\n")
    path = tmp_path / "p.yaml"
    path.write_text("model: {file: m.yaml}\nhorizon: 1\nstart: [0, 0]\ngoal: [1, 0]\n")
    _one_line_error(path, "states[1].name")


def test_a_start_far_outside_the_model_gives_statuses_not_exceptions():
    """A start at the largest magnitude accepted (10^9; 2^63 is refused at load, issue 26):
    the load goes on and the planners report what happens (a singular discrete Gramian, an
    IPOPT failure or its time limit, here 0.1 s): a status, and no plan passed off as verified.
    Most of the time is the re-simulation of each plan from 10^9 failing (CVODES: too much
    work)."""
    from workbench import solve
    from workbench import problem_from_dict
    with pytest.raises(ProblemError, match="limited to"):
        problem_from_dict({"model": {"name": "three_link"}, "horizon": 20,
                           "start": [0, 0.3, 0.6, 2 ** 63], "goal": [-0.3, 0.9, 0.2, 1.0]})
    problem = problem_from_dict({"model": {"name": "three_link"}, "horizon": 20,
                                 "start": [0, 0.3, 0.6, 1e9], "goal": [-0.3, 0.9, 0.2, 1.0]})
    for name in ("lji", "ipopt"):
        result = solve(problem, name, {"time_limit": 0.1} if name == "ipopt" else {"verbose": False})
        assert not result.success and result.status.remedy and result.message, result


def test_messages_are_one_printable_bounded_line():
    from workbench.inputs.errors import one_line
    text = one_line("key \x1b[2J\u200b\u202e\nnext\ttab" + "x" * 5000)
    assert "\n" not in text and "\x1b" not in text and "\u200b" not in text and "\u202e" not in text
    assert "\\x1b" in text and "\\u200b" in text and "\\n" in text and len(text) <= 600


def test_an_internal_error_is_one_line_and_exit_3(monkeypatch, capsys):
    import workbench.cli as cli
    def broken(args):
        raise RuntimeError("CasADi said:\nline two")
    monkeypatch.setattr(cli, "cmd_models", broken)
    assert cli.main(["models"]) == 3
    err = capsys.readouterr().err.strip()
    assert err.startswith("nhplan: internal error: RuntimeError") and "\n" not in err


def test_ipopt_stops_at_its_time_limit(src_paper):
    from workbench import solve
    result = solve(src_paper, "ipopt", {"time_limit": 1e-3, "ipopt": {"tol": 1e-14}})
    assert result.status.value == "time_limit" and not result.success


def test_a_formula_whose_value_is_an_integer_of_many_digits(tmp_path):
    (tmp_path / "m.yaml").write_text("states: [x, y]\ncontrols: [u]\n"
                                     f"affine: {{G: {{u: [1, {'9' * 40}]}}}}\n")
    path = tmp_path / "p.yaml"
    path.write_text("model: {file: m.yaml}\nhorizon: 1\nstart: [0, 0]\ngoal: [1, 0]\n")
    from workbench.models.formulas import as_sx
    assert float(as_sx(10 ** 40, "x")) == 1e40
    with pytest.raises(ProblemError, match="not a finite number"):
        as_sx(10 ** 400, "x")
    assert load_problem(path).model.n == 2             # 1e40 is a float: accepted
    (tmp_path / "m.yaml").write_text("states: [x, y]\ncontrols: [u]\n"
                                     f"affine: {{G: {{u: [1, {'9' * 400}]}}}}\n")
    _one_line_error(path, "")
