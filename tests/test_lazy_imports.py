"""The lazy planner registry and the versions a result records (issue 22, startup): every
declared planner is found on lookup and registers under its name; the versions are those
importlib.metadata reports, read from the installed distributions' folders.  What a fresh
solve does not load is checked with the other module sets in tests/test_startup.py.
"""

from importlib.metadata import version

import pytest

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


@pytest.mark.parametrize("name", ["nhplan", "casadi", "numpy", "matplotlib", "PyYAML", "pyyaml"])
def test_installed_versions_are_those_importlib_metadata_reports(name):
    assert installed_version(name) == version(name)


def test_a_distribution_that_is_not_installed_has_no_version():
    assert installed_version("surely-not-installed-nhplan-test") is None
