"""What a solve does not load (issue 22, startup): the planners it does not use, the run
database's sqlite3, importlib.metadata's email parser; checked in ``sys.modules`` of a
fresh interpreter, not timed.  The versions a result records are those importlib.metadata
reports, read from the installed distributions' folders.
"""

import json
import subprocess
import sys
from importlib.metadata import version

import pytest

from conftest import SRC_PAPER
from workbench.planners import PLANNERS
from workbench.results import installed_version


def test_the_registry_declares_every_planner_and_imports_it_on_lookup():
    declared = list(PLANNERS)
    assert declared == sorted(declared) and {"ipopt", "lji", "lji_energy", "sinusoid",
                                             "best", "ompl_seed"} <= set(declared)
    for name in declared:
        assert name in PLANNERS and PLANNERS[name].name == name
    # importing every declared module registered no planner the registry did not declare
    assert set(PLANNERS._classes) == set(PLANNERS._modules)
    assert "no_such_planner" not in PLANNERS
    with pytest.raises(KeyError):
        PLANNERS["no_such_planner"]


def test_an_ipopt_solve_loads_neither_the_other_planners_nor_sqlite_nor_the_metadata_parser(
        tmp_path):
    out = tmp_path / "run"
    probe = (f"from workbench.cli import main\n"
             f"assert main(['solve', {str(SRC_PAPER)!r}, '--out', {str(out)!r}, '--quiet']) == 0\n"
             f"import json, sys\nprint(json.dumps(sorted(sys.modules)))")
    run = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         cwd=SRC_PAPER.parents[1])
    assert run.returncode == 0, run.stderr
    loaded = set(json.loads(run.stdout.splitlines()[-1]))
    assert "workbench.planners.ipopt" in loaded
    for module in ("workbench.planners.sinusoid", "workbench.planners.portfolio",
                   "workbench.planners.ompl_seed", "sqlite3", "workbench.storage.run_database",
                   "importlib.metadata", "email"):
        assert module not in loaded, module
    written = json.loads((out / "result.json").read_text())["versions"]
    assert written["nhplan"] == version("nhplan")
    assert written["matplotlib"] == version("matplotlib")


@pytest.mark.parametrize("name", ["nhplan", "casadi", "numpy", "matplotlib", "PyYAML", "pyyaml"])
def test_installed_versions_are_those_importlib_metadata_reports(name):
    assert installed_version(name) == version(name)


def test_a_distribution_that_is_not_installed_has_no_version():
    assert installed_version("surely-not-installed-nhplan-test") is None
