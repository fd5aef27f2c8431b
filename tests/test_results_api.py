"""The results from Python: a short repr, named trajectories, and result files read back."""

import numpy as np
import pytest

from workbench import load_result, solve
from workbench.results import save


@pytest.fixture(scope="module")
def result(src_paper):
    return solve(src_paper, solver="ipopt")


def test_the_repr_is_one_short_line(result):
    text = repr(result)
    assert len(text) < 200 and "\n" not in text
    assert "status='solved'" in text and "energy=0.903551" in text


def test_the_trajectory_is_named(result):
    traj = result.trajectory
    v = result.verification
    np.testing.assert_array_equal(traj.t, v.t)
    np.testing.assert_array_equal(traj["theta2"], v.q[:, 2])
    np.testing.assert_array_equal(traj["dtheta1"], v.u[:, 0])
    model = result.problem.model
    end = model.output_function(q=v.q[-1])
    assert traj["x_e"][-1] == pytest.approx(float(end["x_e"]), abs=1e-14)
    with pytest.raises(KeyError, match="no state, control or output"):
        traj["theta3"]


def test_a_result_file_reads_back_to_the_same_plan(result, tmp_path):
    """From another working directory too: the problem's folder is stored in the file."""
    save(result, tmp_path / "run")
    back = load_result(tmp_path / "run" / "result.json")
    assert back.status == result.status and back.solver == "ipopt"
    assert back.energy == pytest.approx(result.energy, rel=1e-12)
    assert back.endpoint_error == pytest.approx(result.endpoint_error, rel=1e-6, abs=1e-13)
    np.testing.assert_allclose(back.trajectory["phi"], result.trajectory["phi"], atol=1e-12)
    assert back.iterations == result.iterations and back.warnings == result.warnings


def test_a_broken_result_file_gets_one_line(tmp_path):
    from workbench.inputs.errors import ProblemError
    path = tmp_path / "result.json"
    path.write_text('{"problem": {}}')
    with pytest.raises(ProblemError, match="not a result file of nhplan"):
        load_result(path)
