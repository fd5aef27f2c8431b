"""Figures of spatial robots (issue 20): the 3-D drawing (links, the base box, its body
frame) against the model's kinematics, the 3-D robot panel, filmstrip and GIF, and the
attitude plot against scipy's rotations.  The result is a re-simulated joint motion (no
planning), so the tests are fast."""

import io

import numpy as np
import pytest
from PIL import Image
from scipy.spatial.transform import Rotation
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from conftest import ROOT
from _t4_problems import loaded
from _t2_reports import fewer_figures
from workbench.dynamics.controls import fourier
from workbench.models import build_model
from workbench.planners.status import Status
from workbench.report import animation, compare, plots, robot, robot3d
from workbench.results import PlanResult
from workbench.verification.verify import verify

SPATIAL = ROOT / "problems" / "spatial"


def _simulated(problem, amplitude=0.3):
    """A PlanResult of a joint motion (a Fourier control), re-simulated, not planned."""
    m = problem.model.m
    control = fourier(problem.T, np.zeros(m), cosines=amplitude * np.eye(m, 2),
                      sines=amplitude * np.eye(m, 2)[::-1])
    return PlanResult(Status.NOT_VERIFIED, "re-simulated", problem, "ipopt", {}, control,
                      verify(problem, control), 0, {}, [], None, {})


@pytest.fixture(scope="module")
def result():
    return _simulated(loaded(SPATIAL / "reorient_arm3.yaml"))


def _rotation(q):
    """scipy's rotation of a quaternion (w, x, y, z)."""
    return Rotation.from_quat(np.asarray(q, float)[..., [1, 2, 3, 0]])


def _outputs(model, q):
    return {k: float(v) for k, v in model.output_function(q=q).items()}


def _box_edges(model, q, edges):
    """The 12 edges of the base box computed independently: centred at the base position
    (x_b, y_b, z_b; the box visual has no offset), along the columns of R(q)."""
    out = _outputs(model, q)
    centre = np.array([out["x_b"], out["y_b"], out["z_b"]])
    R = _rotation(q[:4]).as_matrix()
    corner = {s: centre + R @ (0.5 * np.asarray(edges) * s)
              for s in map(tuple, np.array(np.meshgrid(*[[-1, 1]] * 3)).reshape(3, -1).T)}
    return [(corner[a], corner[b]) for a in corner for b in corner
            if a < b and sum(x != y for x, y in zip(a, b)) == 1]


def _has_segment(lines, a, b, atol=1e-9):
    for line in lines:
        pts = np.array(line.get_data_3d())
        if pts.shape[1] == 2 and (np.allclose(pts.T, [a, b], atol=atol)
                                  or np.allclose(pts.T, [b, a], atol=atol)):
            return True
    return False


def test_the_3d_drawing_is_the_models_kinematics():
    """At random attitudes and joints of both library robots: the end effector's chain ends
    at (x_e, y_e, z_e), the box has the URDF's size and sits at the base position turned by
    R(q) (scipy), the body frame's axes are R(q)'s columns, and the arm leaves the box on
    its surface."""
    rng = np.random.default_rng(3)
    for name, edge in (("space_arm3", 1.0), ("space_iiwa14", 1.2)):
        model = build_model(name)        # no problem file: its initial control's Gramian
        for _ in range(3):
            att = rng.normal(size=4)
            q = np.concatenate([att / np.linalg.norm(att), rng.uniform(-2, 2, model.m)])
            parts = dict(zip(model.drawing_3d, robot3d.parts(model, q)))
            out = _outputs(model, q)
            chains = [p for p, kind in parts.values() if kind == "chain"]
            assert any(np.allclose(c[:, -1], [out["x_e"], out["y_e"], out["z_e"]], atol=1e-12)
                       for c in chains)
            box, = [p for p, kind in parts.values() if kind == "box"]
            R = _rotation(q[:4]).as_matrix()
            base = np.array([out["x_b"], out["y_b"], out["z_b"]])
            np.testing.assert_allclose(box.mean(axis=1), base, atol=1e-12)
            local = R.T @ (box - base[:, None])          # in the base frame: a cube
            np.testing.assert_allclose(np.abs(local), edge / 2, atol=1e-12)
            frame, = [p for p, kind in parts.values() if kind == "frame"]
            np.testing.assert_allclose(frame[:, 0], base, atol=1e-12)
            axes = frame[:, 1:] - frame[:, :1]
            np.testing.assert_allclose(axes / np.linalg.norm(axes, axis=0), R, atol=1e-12)
            for c in chains:                             # mounted on a face of the box
                mount = R.T @ (c[:, 0] - base)
                assert np.max(np.abs(mount)) == pytest.approx(edge / 2, abs=1e-12)


def test_a_base_without_a_box_visual_is_drawn_as_its_equivalent_box(tmp_path):
    """No box visual: the box of uniform density with the base's mass and inertia, so the
    box drawn has edges a_i with m (a_j^2 + a_k^2) / 12 = I_i."""
    text = (ROOT / "workbench" / "library" / "robots" / "space_arm3.urdf").read_text()
    text = text.replace('<visual><geometry><box size="1 1 1"/></geometry></visual>', "")
    text = text.replace('ixx="16.6667" ixy="0" ixz="0" iyy="16.6667" iyz="0" izz="16.6667"',
                        'ixx="10" ixy="0" ixz="0" iyy="20" iyz="0" izz="25"')
    (tmp_path / "bare.urdf").write_text(text)
    from workbench.models.urdf_spatial import load_spatial_urdf
    model = load_spatial_urdf(tmp_path / "bare.urdf", {"urdf": "bare.urdf", "spatial": True})
    q = np.concatenate([[1, 0, 0, 0], np.zeros(model.m)])
    box, = [p for p, kind in robot3d.parts(model, q) if kind == "box"]
    local = box - box.mean(axis=1, keepdims=True)                # axes along x, y, z here
    a = 2 * np.abs(local).max(axis=1)
    m = 100.0
    np.testing.assert_allclose(m * np.array([a[1] ** 2 + a[2] ** 2, a[0] ** 2 + a[2] ** 2,
                                             a[0] ** 2 + a[1] ** 2]) / 12, [10, 20, 25],
                               rtol=1e-12)


def test_the_robot_panel_is_3d_and_draws_the_kinematics(result):
    """The robot figure of a spatial result: 3-D axes with equal scales, the plan's last
    chain ending at the end effector of the last state, the box's 12 edges where the base
    is, translucent faces, labels with units."""
    model, v = result.problem.model, result.verification
    ax, = robot.plot_robot(result, count=3)
    assert ax.name == "3d"
    assert (ax.get_xlabel(), ax.get_ylabel(), ax.get_zlabel()) == ("x [m]", "y [m]", "z [m]")
    spans = [np.ptp(lim) for lim in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())]
    np.testing.assert_allclose(spans, spans[0])
    mine, = [line for line in ax.get_lines() if line.get_label() == result.solver + " (" +
             result.status.value + ")"]
    out = _outputs(model, v.q[-1])
    np.testing.assert_allclose(np.array(mine.get_data_3d())[:, -1],
                               [out["x_e"], out["y_e"], out["z_e"]], atol=1e-12)
    for a, b in _box_edges(model, v.q[-1], (1, 1, 1)):
        assert _has_segment(ax.get_lines(), a, b)
    assert any(isinstance(c, Poly3DCollection) for c in ax.collections)
    assert {"base x axis", "base y axis", "base z axis", "goal"} <= {
        t.get_text() for t in ax.get_legend().get_texts()}


def test_the_filmstrip_and_the_gif_are_3d(result, monkeypatch):
    """Every snapshot of the filmstrip draws the robot (black) at its instant: the chain's
    end is the end effector there and the box's edges are where the base is (the figure
    that filmstrip() renders, kept); the GIF has its frames and size."""
    model = result.problem.model
    drawn, draw = [], animation.filmstrip_figure
    monkeypatch.setattr(animation, "filmstrip_figure",
                        lambda *args, **kw: drawn.append(draw(*args, **kw)) or drawn[-1])
    png = Image.open(io.BytesIO(animation.filmstrip(result, count=3)))
    fig, = drawn
    shots = animation.frames(result, 3)
    axes = [a for a in fig.axes if a.name == "3d"]
    assert len(axes) == 3
    for ax, shot in zip(axes, shots):
        out = _outputs(model, shot["q"])
        tip = [out["x_e"], out["y_e"], out["z_e"]]
        black = [l for l in ax.get_lines() if l.get_color() == "black"]
        assert any(np.allclose(np.array(l.get_data_3d())[:, -1], tip, atol=1e-12)
                   for l in black if np.array(l.get_data_3d()).shape[1] > 2)
        for a, b in _box_edges(model, shot["q"], (1, 1, 1)):
            assert _has_segment(black, a, b)
        np.testing.assert_allclose(shot["trace"][:, -1], tip, atol=1e-9)
    assert png.format == "PNG" and 800 < png.width < 3000 and 300 < png.height < 2000
    gif = Image.open(io.BytesIO(animation.gif(result, count=2, size=(320, 240))))
    assert gif.format == "GIF" and gif.n_frames == 2 and gif.size == (320, 240)


def test_the_attitude_plot_is_the_rotation_from_the_start(result):
    """The angle drawn at each t equals the angle of R(q(0))^T R(q(t)) (scipy), and the
    axis drawn its unit rotation vector (in the start's base frame)."""
    axes = plots.plot_attitude(result)
    q = result.verification.q[:, :4]
    relative = _rotation(q[0]).inv() * _rotation(q)
    want = relative.magnitude()
    assert want.max() > 0.05                                 # the base does turn
    lines = [ax.get_lines()[0] for ax in axes]
    np.testing.assert_allclose(lines[0].get_xdata(), result.verification.t)
    np.testing.assert_allclose(lines[0].get_ydata(), want, atol=1e-9)
    rotvec = relative.as_rotvec()
    shown = want > 1e-2
    for k in range(3):
        np.testing.assert_allclose(lines[k + 1].get_ydata()[shown],
                                   rotvec[shown, k] / want[shown], atol=1e-7)
    assert np.isnan(lines[1].get_ydata()[0])                 # no axis at the start
    assert axes[0].get_ylabel() == "angle [rad]" and axes[-1].get_xlabel() == "time t [s]"


def test_compare_writes_the_attitude_and_the_3d_robot_for_spatial_models_only(
        result, tmp_path, src_paper, monkeypatch):
    fewer_figures(monkeypatch, "attitude", "robot")      # which apply is still figures()'s
    entry = compare.Entry(result.solver, result, result.status.value, result.message)
    compare.write(result.problem, [entry], tmp_path / "r", "reorient_arm3.yaml",
                  formats=("png",))
    for stem in ("attitude", "robot"):
        image = Image.open(tmp_path / "r" / "figures" / f"{stem}.png")
        assert image.width > 500 and image.height > 400
    assert "attitude.png" in (tmp_path / "r" / "report.md").read_text()
    planar = plots.figures([_simulated(src_paper, 0.05)], only={"attitude", "robot"})
    assert "attitude" not in planar and planar["robot"].axes[0].name == "rectilinear"



def test_keep_out_spheres_are_drawn_where_the_constraint_is():
    """The sphere drawn is the one the constraint keeps the end effector out of: at random
    states g(q) = |p_e(q) - c|^2 - r^2 with the drawn centre c and radius r; the 3-D axes
    hold it whole."""
    import casadi as ca
    problem = loaded(SPATIAL / "keep_out_arm3.yaml")
    model = problem.model
    (name, centre, radius), = robot3d.keep_out_spheres(problem, model.roles["point"])
    constraint, = [c for c in problem.constraints.path if c.name == name]
    g = ca.Function("g", [model.q], [constraint.expr])
    rng = np.random.default_rng(5)
    for _ in range(3):
        att = rng.normal(size=4)
        q = np.concatenate([att / np.linalg.norm(att), rng.uniform(-2, 2, model.m)])
        out = _outputs(model, q)
        tip = np.array([out["x_e"], out["y_e"], out["z_e"]])
        assert float(g(q)) == pytest.approx(np.sum((tip - centre) ** 2) - radius ** 2,
                                            abs=1e-12)
    ax, = robot.plot_robot(_simulated(problem), count=2)
    assert f"keep out: {name}" in {t.get_text() for t in ax.get_legend().get_texts()}
    assert sum(isinstance(c, Poly3DCollection) for c in ax.collections) == 2   # box, sphere
    for k, lim in enumerate((ax.get_xlim(), ax.get_ylim(), ax.get_zlim())):
        assert lim[0] <= centre[k] - radius and centre[k] + radius <= lim[1]
