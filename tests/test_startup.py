"""Startup (issue 22): what a command imports, checked in ``sys.modules`` of a fresh
interpreter, not timed (a time depends on the machine's load; a module set does not).

``import workbench.cli`` loads neither numpy nor CasADi (the public names of ``workbench``
are imported on first use); the solve path and a whole ``nhplan solve --out`` load none of
the heavy optional libraries (SymPy, matplotlib, SciPy, pandas, Dask), and listing the model
library loads no SymPy; the command line runs OpenBLAS on one thread unless the user chose,
with the same result to the last digit.
"""

import json
import os
import subprocess
import sys

import pytest

from conftest import SRC_PAPER

HEAVY = ("sympy", "matplotlib", "scipy", "pandas", "dask", "distributed", "yourdfpy", "tqdm",
         "markdown")
UNUSED_BY_AN_IPOPT_SOLVE = ("workbench.planners.sinusoid", "workbench.planners.portfolio",
                            "workbench.planners.ompl_seed", "sqlite3",
                            "workbench.storage.run_database", "importlib.metadata", "email",
                            "numpy.random")
"""Loaded on first use only: the other planners (a lazy registry), the run database,
importlib.metadata's email parser (a result's versions come from the dist-info folders),
and numpy.random (the checks made when a model is read draw their points with Python's
``random``: ``workbench.models.probes``)."""


PRINT_LOADED = (f"import json, sys\nprint('loaded:', json.dumps(sorted(m for m in "
                f"{(*HEAVY, *UNUSED_BY_AN_IPOPT_SOLVE, 'numpy', 'casadi')!r} "
                f"if m in sys.modules)))")
"""Code that prints the modules of HEAVY, UNUSED_BY_AN_IPOPT_SOLVE, numpy and casadi loaded."""


def loaded_along(*steps: str) -> list[set]:
    """The modules (of HEAVY, UNUSED_BY_AN_IPOPT_SOLVE, numpy and casadi) one fresh
    interpreter has loaded after each of the pieces of code ``steps``, run in turn."""
    probe = "\n".join(f"{code}\n{PRINT_LOADED}" for code in steps)
    run = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         env=os.environ, cwd=SRC_PAPER.parents[1])
    assert run.returncode == 0, run.stderr
    return [set(json.loads(line.removeprefix("loaded:"))) for line in run.stdout.splitlines()
            if line.startswith("loaded:")]


def loaded_after(code: str) -> set:
    """The modules a fresh interpreter has loaded after ``code``."""
    return loaded_along(code)[0]


def test_the_command_line_module_imports_neither_numpy_nor_casadi():
    # one interpreter: workbench.cli imports the package first, so the second set is that
    # of a fresh ``import workbench.cli``
    assert loaded_along("import workbench", "import workbench.cli") == [set(), set()]


@pytest.fixture(scope="module")
def solve_process(tmp_path_factory):
    """One fresh interpreter: the modules loaded after importing the solve path, then after
    a whole ``nhplan solve --out`` (which imports that path first), and its folder."""
    out = tmp_path_factory.mktemp("startup") / "run"
    imported, solved = loaded_along(
        "import workbench.solve, workbench.results, workbench.planners",
        f"from workbench.cli import main\nassert main(['solve', {str(SRC_PAPER)!r}, '--out', "
        f"{str(out)!r}, '--quiet']) == 0")
    return imported, solved, out


def test_the_solve_path_imports_no_heavy_library(solve_process):
    assert solve_process[0] == {"numpy", "casadi"}


def test_a_solve_without_figures_imports_no_heavy_library(solve_process):
    _, loaded, out = solve_process
    assert loaded == {"numpy", "casadi"}
    written = json.loads((out / "result.json").read_text())
    assert written["versions"]["matplotlib"]      # its version is read without importing it


def test_listing_the_model_library_does_not_import_sympy():
    loaded = loaded_after("import contextlib, io\nfrom workbench.cli import main\n"
                          "with contextlib.redirect_stdout(io.StringIO()) as shown:\n"
                          "    assert main(['models']) == 0\n"
                          "assert 'src_manipulator:' in shown.getvalue()")
    assert "sympy" not in loaded and "matplotlib" not in loaded


def test_the_public_names_resolve_on_first_use():
    code = ("import sys, types\nimport workbench.solve\nimport workbench\n"
            "from workbench import *\n"
            "assert callable(solve) and workbench.solve is solve, workbench.solve\n"
            "assert isinstance(controls, types.ModuleType) and controls.__name__ == "
            "'workbench.dynamics.controls'\n"
            "assert {'ipopt', 'lji', 'sinusoid'} <= set(PLANNERS) and callable(plot_states)\n"
            "assert set(workbench.__all__) <= set(dir(workbench))\n"
            "try:\n    workbench.no_such_name\nexcept AttributeError as e:\n"
            "    assert 'no_such_name' in str(e)\nelse:\n    raise AssertionError\n")
    assert "matplotlib" in loaded_after(code)       # the plot helpers, asked for by *


THREADS = ("from workbench.cli import main\nimport os\nmain(['solve', {problem!r}, '--out', "
           "{out!r}, '--quiet'])\nprint(os.environ.get('OPENBLAS_NUM_THREADS'))")


def _solve_threads(tmp_path, name: str, env: dict) -> tuple[str, str]:
    out = tmp_path / name
    code = THREADS.format(problem=str(SRC_PAPER), out=str(out))
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={k: v for k, v in {**os.environ, **env}.items()
                              if not k.endswith("_NUM_THREADS") or k in env},
                         cwd=SRC_PAPER.parents[1])
    assert run.returncode == 0, run.stderr
    return run.stdout.splitlines()[-1], (out / "trajectories.csv").read_text()


def test_the_command_line_picks_one_blas_thread_unless_told_and_the_result_is_the_same(tmp_path):
    threads, one = _solve_threads(tmp_path, "default", {})
    assert threads == "1"
    threads, two = _solve_threads(tmp_path, "two", {"OPENBLAS_NUM_THREADS": "2"})
    assert threads == "2" and one == two                          # the user's choice kept
