"""The benchmark's yardsticks measure what they claim (speed itself is measured by
``nhplan bench``, never asserted in a test)."""

import pytest

from workbench import solve
from workbench.study import benchmark

from conftest import ROOT


def test_the_plain_opti_script_is_ipopts_transcription(src_paper):
    """Piecewise-constant controls, 4 RK4 sub-steps: the same NLP, so the same minimum."""
    seconds, iterations, energy = benchmark.plain_opti(src_paper, N=40)
    r = solve(src_paper, solver="ipopt", settings={"N": 40, "M": 4}, yardstick=False)
    assert r.success and iterations > 0 and seconds > 0
    assert energy == pytest.approx(r.energy, rel=1e-7)


def test_startup_is_measured_against_import_casadi():
    ratios = benchmark.startup(ROOT / "problems" / "src_paper.yaml", repeat=1)
    assert ratios["startup/import casadi"] > 1.0     # a solve does more than import CasADi
    assert ratios["startup/import casadi, 1 BLAS thread"] > 1.0
    assert ratios["import workbench.solve/import casadi"] > 0.0


def test_ratios_need_both_tasks(tmp_path, capsys):
    assert benchmark.ratios(tmp_path) == {}
    assert "skipped" in capsys.readouterr().out
