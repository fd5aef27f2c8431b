"""Figures a reviewer accepts (issue 25): each planner told apart in every figure, the robot
in the inertial frame with units, slide-sized animations, honest histories, tables that
fit, sweep reports that keep "does not apply" apart from "failed", notebook helpers."""

import copy
import io
import re

import numpy as np
import pytest
from PIL import Image

from conftest import ROOT
from shared_plans import paper_plan, unicycle_plan
from workbench import load_problem
from workbench.report import animation, compare, plots, robot, style
from workbench.study.sweep import report as sweep_report

PLANNERS = ("ipopt", "lji", "lji_energy", "sinusoid")


@pytest.fixture(scope="module")
def results():
    return [paper_plan(name) for name in PLANNERS]


def _planner_lines(ax):
    return {line.get_label(): line for line in ax.get_lines() if line.get_label() in PLANNERS}


def test_every_planner_has_its_own_colour_line_style_and_marker(results):
    """Read back from the Line2D objects: distinct colours and distinct line styles per
    planner, the same in every figure; the wider (solid) line lies under the narrower."""
    seen = {}
    for fig in (plots.states(results), plots.control_signals(results)):
        for ax in fig.axes:
            lines = _planner_lines(ax)
            assert set(lines) == set(PLANNERS)
            for name, line in lines.items():
                look = (line.get_color(), line.get_linestyle(), line.get_marker())
                assert seen.setdefault(name, look) == look          # the same everywhere
            by_width = sorted(lines.values(), key=lambda l: -l.get_linewidth())
            assert [l.get_zorder() for l in by_width] == sorted(l.get_zorder() for l in by_width)
    for part in range(3):                     # colour, line style, marker: each distinct
        assert len({look[part] for look in seen.values()}) == len(PLANNERS)
    assert seen["ipopt"][1] != seen["lji_energy"][1]                 # the case reported
    # a planner without a declared style: stable, and apart from the declared ones
    assert style.planner_style("my_planner") == style.planner_style("my_planner")
    assert style.color("my_planner") not in {look[0] for look in seen.values()}


def test_the_robot_figure_has_one_panel_per_planner_with_units(results):
    fig = robot.snapshots(results, count=4)
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in axes] == list(PLANNERS)
    for ax in axes:
        assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]"
        assert ax.get_xlim() == axes[0].get_xlim() and ax.get_ylim() == axes[0].get_ylim()
    for fig in (plots.states(results), plots.control_signals(results)):
        assert all(re.search(r"\[(rad|rad/s)\]$", ax.get_ylabel()) for ax in fig.axes)
        assert fig.axes[-1].get_xlabel() == "time t [s]"


def _turned(points, by):
    c, s = np.cos(by), np.sin(by)
    return np.array([[c, -s], [s, c]]) @ points


def test_a_base_frame_drawing_is_turned_by_the_base_rotation(results):
    """The SRC declares its drawing in the base frame (phi nowhere in it): drawn at
    phi = pi/2 its base is the declared one turned by pi/2, (x, y) -> (-y, x), and the
    figure's base squares are the declared ones turned by the plan's phi.  A drawing that
    moves with its orientation (the unicycle's) is not turned again."""
    model = results[0].problem.model
    declared = np.array(model.drawing_function([np.pi / 2, 0.3, 0.5])[0])   # the base
    assert list(model.drawing)[0] == "base" and declared.shape == (2, 4)
    # the figure: the first panel's base squares (4 corners, closed) at the 3 instants
    r = results[0]
    ax = robot.snapshots(results, count=3).axes[0]
    squares = [np.c_[l.get_xdata(), l.get_ydata()][:4].T for l in ax.get_lines()
               if len(l.get_xdata()) == 5]
    phi = r.verification.q[-1, 0]
    assert abs(phi) > 0.1                                         # a real rotation
    np.testing.assert_allclose(squares[2], _turned(declared, phi), atol=1e-9)
    np.testing.assert_allclose(squares[0], declared, atol=1e-12)   # phi(0) = 0
    at90 = next(p for p, closed in robot.polylines(model, [np.pi / 2, 0.3, 0.5]) if closed)
    np.testing.assert_allclose(at90, np.array([-declared[1], declared[0]]), atol=1e-12)
    assert robot.base_angle(model) == "phi"
    three = load_problem(ROOT / "problems" / "urdf_three_link.yaml").model
    assert robot.base_angle(three) == "phi"
    unicycle = load_problem(ROOT / "problems" / "library" / "unicycle.yaml").model
    assert robot.base_angle(unicycle) is None


@pytest.fixture(scope="module")
def unicycle_plans():
    return [unicycle_plan(name) for name in ("ipopt", "sinusoid")]


def test_gif_frames_are_slide_sized_labelled_and_fill_the_frame(unicycle_plans):
    plan = unicycle_plans[0]
    image = Image.open(io.BytesIO(animation.gif(plan, count=3, size=(1000, 700))))
    assert image.size[0] >= 1000 and image.size[1] >= 700 and image.n_frames == 3
    dark = np.asarray(image.convert("L")) < 100
    cols = np.flatnonzero(dark.mean(axis=0) > 0.5)           # the axes' vertical spines
    rows = np.flatnonzero(dark.mean(axis=1) > 0.5)
    assert cols[-1] - cols[0] > 0.85 * image.size[0]          # no white bands beside
    assert rows[-1] - rows[0] > 0.8 * image.size[1]           # nor above and below
    lims = animation.limits(unicycle_plans, [animation.frames(r, 10) for r in unicycle_plans])
    fig = animation.filmstrip_figure(plan, count=4, lims=lims)
    for ax in fig.axes:
        assert (ax.get_xlim(), ax.get_ylim()) == lims
        assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]"
        marks = {l.get_label(): l.get_marker() for l in ax.get_lines()}
        assert marks.get("goal") == "*" and marks.get("start") == "o"
        goal = next(l for l in ax.get_lines() if l.get_label() == "goal").get_xydata()[0]
        np.testing.assert_allclose(goal, plan.problem.qd[:2])


def test_the_energy_history_breaks_where_the_iteration_count_restarts(results):
    lji = copy.copy(results[1])
    lji.history = results[1].history + results[1].history[:3]       # a restart at 0
    ax = plots.energy_history([lji]).axes[0]
    x, y = ax.get_lines()[0].get_xdata(), ax.get_lines()[0].get_ydata()
    n = len(results[1].history)
    assert len(x) == n + 4 and np.isnan(x[n]) and np.isnan(y[n])
    assert np.all(np.diff(x[:n]) > 0) and np.all(np.diff(x[n + 1:]) > 0)
    ax = plots.homotopy_error([lji]).axes[0]
    assert np.isnan(ax.get_lines()[0].get_xdata()).sum() == 1


def _min_table_width(page: str) -> float:
    """The narrowest the first table can be laid out: per column the longest word (a whole
    header where headers do not wrap), at 7.5 px a character, plus padding and border."""
    css = page[page.index("<style>"):page.index("</style>")]
    nowrap = bool(re.search(r"th \{[^}]*nowrap", css))
    table = page[page.index("<table>"):page.index("</table>")]
    heads = re.findall(r"<th>(.*?)</th>", table)
    cells = [re.findall(r"<td>(.*?)</td>", row) for row in re.findall(r"<tr[^>]*>(.*?)</tr>",
                                                                        table)[1:]]
    width = 0.0
    for i, head in enumerate(heads):
        words = [head] if nowrap else head.split()
        words += [w for row in cells for w in row[i].split()]
        width += 7.5 * max(len(w) for w in words) + 14
    return width


def test_the_html_table_fits_the_page(results, src_paper):
    entries = [compare.Entry(r.solver, r, r.status, r.message) for r in results]
    rows = [compare.row(e, src_paper.model) for e in entries]
    page = compare.html_report(src_paper, entries, rows, {}, "nhplan compare x")
    width = int(re.search(r"max-width: (\d+)px", page).group(1))
    assert _min_table_width(page) < width <= 1400 - 2 * 32
    assert "overflow-x: auto" in page                     # and a wider one would scroll


def _rows():
    """A sweep over (a, b, c) with c not drawn: planner p verified or failed, planner s
    not applicable on half the tasks."""
    rows, task = [], 0
    for a in (0.0, 1.0):
        for b in (0.0, 1.0):
            for c in (5.0, 6.0):
                for planner, ok, fails_as in (("p", task % 3 != 0, "max_iterations"),
                                              ("s", task % 2 == 1, "not_applicable")):
                    status = "solved" if ok else fails_as
                    rows.append({"id": len(rows), "task": task, "repeat": 0, "planner": planner,
                                 "solver": "ipopt" if planner == "p" else "sinusoid",
                                 "success": int(bool(ok)), "status": status,
                                 "energy": 1.0 + task if ok else None,
                                 "solve_time": None if status == "not_applicable" else
                                 0.1 * (task + 1),
                                 "inputs": {"a": a, "b": b, "c": c}})
                task += 1
    return rows


SPEC = {"axes": [{"path": "a", "kind": "values", "values": [0.0, 1.0]},
                 {"path": "b", "kind": "values", "values": [0.0, 1.0]},
                 {"path": "c", "kind": "values", "values": [5.0, 6.0]}]}


def test_a_sweep_report_keeps_not_applicable_apart_and_shows_every_run():
    rows, planners = _rows(), ["p", "s"]
    found = sweep_report.analyse(rows, planners)
    s = found["stats"]["s"]
    assert s["not_applicable"] == 4 and s["rate"] == 1.0          # 4 of 4 applicable runs
    table = sweep_report.tables("x", SPEC, rows, found, planners)[0]
    assert "not applicable" in table[1]
    assert table[2][1][table[1].index("not applicable")] == 4
    figs = sweep_report.figures(rows, planners, SPEC, found)
    # the time plot: every failed run of p drawn at its solve time
    failed = sorted(r["solve_time"] for r in rows if r["planner"] == "p" and not r["success"])
    marks = [l for l in figs["solve_time"].axes[0].get_lines() if l.get_marker() == "x"]
    assert sorted(np.concatenate([l.get_xdata() for l in marks])) == pytest.approx(failed)
    # the task map: 8 tasks over (a, b) drawn as 8 points, not 4, in either panel
    for ax, planner in zip(figs["task_map"].axes, planners):
        points = [np.c_[l.get_xdata(), l.get_ydata()] for l in ax.get_lines()]
        points += [c.get_offsets() for c in ax.collections if len(c.get_offsets())]
        points = np.vstack(points)
        assert len(points) == 8 and len(np.unique(points.round(9), axis=0)) == 8
        assert "differing in c" in ax.get_title()
        na = [l for l in ax.get_lines() if l.get_label().startswith("not applicable")]
        assert bool(na) == (planner == "s")


def test_plot_helpers_take_a_result_or_a_list_and_return_their_axes(results):
    import matplotlib.pyplot as plt
    import workbench.report as report
    for name in ("plot_states", "plot_controls", "plot_robot", "plot_path",
                 "plot_energy_history", "plot_orientation"):
        assert getattr(report, name).__doc__
    axes = report.plot_states(results[0])
    assert len(axes) == 3 and [l.get_label() for l in axes[0].get_lines()] == ["ipopt"]
    fig, given = plt.subplots(2, 1)
    assert list(report.plot_controls(results, ax=given)) == list(given)
    assert len(given[0].get_lines()) == len(PLANNERS)
    fig, one = plt.subplots()
    assert report.plot_robot(results[1], ax=one) == [one] and one.get_title() == "lji"
    assert report.plot_energy_history(results, ax=one) is one
    with pytest.raises(ValueError, match="expected 3 axes"):
        report.plot_states(results, ax=one)
