"""The results from Python: a short repr, named trajectories, and result files read back."""

import numpy as np
import pytest

from shared_plans import paper_plan
from workbench import Trajectory, load_result
from workbench.results import save


@pytest.fixture(scope="module")
def result():
    return paper_plan("ipopt")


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


def test_the_trajectory_is_a_mapping_of_every_name(result):
    traj, model = result.trajectory, result.problem.model
    names = ["t", *model.state_names, *model.control_names, *model.outputs]
    assert traj.keys() == names == list(traj) and len(traj) == len(names)
    assert "theta1" in traj and "x_e" in traj and "theta3" not in traj
    np.testing.assert_array_equal(traj["t"], result.verification.t)
    assert list(dict(traj)) == names and traj.get("theta3") is None
    assert result.keys() == names and "phi" in result and list(result) == names
    np.testing.assert_array_equal(result["theta2"], traj["theta2"])


def test_the_dataframe_is_the_trajectory(result):
    traj = result.trajectory
    for df in (traj.to_dataframe(), result.to_dataframe()):
        assert list(df.columns) == traj.keys() and len(df) == len(traj.t)
        for name in traj:
            np.testing.assert_array_equal(df[name].to_numpy(), traj[name])


def test_every_repr_is_one_short_line(result):
    traj = result.trajectory
    assert repr(traj) == (f"Trajectory({len(traj.t)} samples, t in [0, 20] s, states: phi, "
                          "theta1, theta2; controls: dtheta1, dtheta2; outputs: x_e, y_e, "
                          "alpha, beta)")
    segments = len(result.control.breakpoints) - 1
    assert repr(result.control) == (f"Control(kind='piecewise_polynomial', m=2, "
                                    f"segments={segments}, T=20)")
    many = Trajectory(np.linspace(0, 1, 3), {f"q{i}_{'x' * 40}": None for i in range(40)},
                      {f"u{i}": None for i in range(40)}, {})
    assert len(repr(many)) < 300 and "(34 more)" in repr(many) and "outputs: none" in repr(many)
    for obj in (result, traj, result.control):
        assert len(repr(obj)) < 300 and "\n" not in repr(obj)


def test_save_writes_a_folder_that_loads_back(result, tmp_path):
    written = result.save(tmp_path / "new" / "run")
    assert sorted(p.name for p in written) == ["result.json", "trajectories.csv"]
    back = load_result(tmp_path / "new" / "run")                # the folder
    assert back.energy == pytest.approx(result.energy, rel=1e-12)
    csv = np.loadtxt(tmp_path / "new" / "run" / "trajectories.csv", delimiter=",", skiprows=1)
    for i, name in enumerate(result.trajectory):
        np.testing.assert_array_equal(csv[:, i], result.trajectory[name])


def test_a_result_without_a_plan_has_no_names(result):
    from dataclasses import replace
    from workbench import InputError, Status
    failed = replace(result, status=Status.NOT_APPLICABLE, control=None, verification=None)
    assert failed.keys() == [] and "t" not in failed and failed.trajectory is None
    with pytest.raises(InputError, match="^to_dataframe: the result has no trajectory"):
        failed.to_dataframe()
    with pytest.raises(InputError, match=r"^result\[\.\.\.\]: the result has no trajectory"):
        failed["theta1"]
