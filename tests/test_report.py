"""Comparison reports: figures that show what they should, tables equal to the result files."""

import json
import re

import numpy as np
import pytest

from conftest import ROOT, SRC_PAPER, paper_text
from shared_plans import paper_plan
from workbench import problem_from_dict
from workbench.cli import main
from workbench.report import compare, plots


@pytest.fixture(scope="module")
def results():
    return [paper_plan(name) for name in ("ipopt", "lji", "sinusoid")]


def _labels(ax):
    return [line.get_label() for line in ax.get_lines() if not line.get_label().startswith("_")]


def test_figures_have_one_labelled_line_per_planner(results):
    figs = plots.figures(results)
    # phi is a state: its panel is in "states", no separate orientation figure
    assert set(figs) == {"path", "states", "controls", "energy_history", "homotopy_error",
                         "robot"}
    colours = {}
    for name, fig in figs.items():
        for ax in fig.axes:
            assert ax.get_xlabel() or name in ("states", "controls")
            assert ax.get_ylabel()
            for line in ax.get_lines():
                label = line.get_label()
                if label in ("ipopt", "lji", "sinusoid"):
                    colours.setdefault(label, line.get_color())
                    assert line.get_color() == colours[label]      # same colour everywhere
        if name not in ("energy_history", "homotopy_error", "robot"):      # checked below
            assert _labels(fig.axes[0])[:3] == ["ipopt", "lji", "sinusoid"]
    assert [ax.get_title() for ax in figs["robot"].axes] == ["ipopt", "lji", "sinusoid"]
    ee = figs["path"].axes[0]
    assert _labels(ee) == ["ipopt", "lji", "sinusoid", "start", "goal"]
    # the drawn path is the verified trajectory: it ends at the goal marker
    goal = ee.get_lines()[-1].get_xydata()[0]
    for line in ee.get_lines()[:3]:
        np.testing.assert_allclose(line.get_xydata()[-1], goal, atol=1e-8)
    energy = figs["energy_history"].axes[0]
    counts = {line.get_label(): np.isfinite(line.get_xdata()).sum()
              for line in energy.get_lines()}
    assert counts["sinusoid (closed form)"] == 2                 # a level line
    assert counts["lji"] == results[1].iterations + 1
    feasible = [h for h in results[0].history if h["infeasibility"] <= plots.FEASIBLE]
    assert counts["ipopt"] == len(feasible) < len(results[0].history)
    errors = figs["homotopy_error"].axes[0]
    assert errors.get_yscale() == "log"
    lji = next(line for line in errors.get_lines() if line.get_label() == "lji")
    np.testing.assert_allclose(lji.get_ydata(), [h["error"] for h in results[1].history])
    assert len(figs["states"].axes) == 3 and len(figs["controls"].axes) == 2


def test_metrics_are_integrals_of_the_verified_trajectory(results, src_paper):
    """state energy and end-effector path length, integrated with the state by CVODES,
    against a dense re-simulation summed by the trapezoidal rule and a polyline."""
    from workbench.dynamics.simulate import simulate
    model = src_paper.model
    for r in results:
        t, q = simulate(model.dynamics, r.control, src_paper.q0, samples_per_segment=
                        max(1, 8000 // r.control.segments))
        u = r.control(t)
        qdot = np.array(model.dynamics.map(len(t))(q.T, u.T)).T
        assert r.verification.state_energy == pytest.approx(
            np.trapezoid(np.sum(qdot ** 2, axis=1), t), rel=1e-4)
        out = model.output_function.map(len(t))(q.T)
        xe, ye = np.array(out[0]).ravel(), np.array(out[1]).ravel()
        polyline = np.sum(np.hypot(np.diff(xe), np.diff(ye)))
        assert r.verification.path_length == pytest.approx(polyline, rel=1e-5)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """``nhplan compare`` of the paper's task by two iterative planners and the closed form,
    ipopt on a grid too coarse to verify (4 intervals, one RK4 step each): every kind of
    row, a failure among them.  Written once, only read by the tests.  Every figure, in PNG
    only (the command line's formats, which reach compare.write: the SVGs, a third of the
    figures' time, are test_solve_plot_writes_figures')."""
    import workbench.cli as cli
    folder = tmp_path_factory.mktemp("compare")
    path = folder / "problem.yaml"
    path.write_text(paper_text().replace(f"settings: {ROOT / 'configs'}/ipopt.yaml",
                                         "settings: {N: 4, M: 1}"))
    out = folder / "report"
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(cli, "_formats", lambda args: ("png",))
        code = main(["compare", str(path), "--solvers", "ipopt,lji,sinusoid", "--out",
                     str(out)])
    return out, code


def test_compare_report_matches_the_result_files(report):
    out, _ = report
    md = (out / "report.md").read_text()
    rows = [line for line in md.splitlines() if re.match(r"\| (ipopt|lji|sinusoid) \|", line)]
    assert len(rows) == 3
    for line in rows:
        cells = [c.strip() for c in line.strip("|").split("|")]
        data = json.loads((out / cells[0] / "result.json").read_text())
        m = data["metrics"]
        assert cells[1] == data["status"]
        assert float(cells[2]) == pytest.approx(m["verified_endpoint_error"], rel=1e-4)
        assert float(cells[3]) == pytest.approx(m["control_energy"], rel=1e-5)
        assert float(cells[4]) == pytest.approx(m["state_energy"], rel=1e-5)
        assert float(cells[6]) == pytest.approx(m["path_length"], rel=1e-5)
        if cells[0] == "sinusoid":                     # a closed form: no iterations to count
            assert cells[7] == "–" and data["stats"]["iterations"] == 0
        else:
            assert int(cells[7]) == data["stats"]["iterations"]
        traj = np.loadtxt(out / cells[0] / "trajectories.csv", delimiter=",", skiprows=1)
        assert float(cells[5]) == pytest.approx(np.abs(traj[:, 1]).max(), rel=1e-5)
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") == 6     # path, robot, states, controls,
    #                                                       energy and error histories
    assert "http" not in html.replace("http-equiv", "")          # readable offline
    assert "nhplan compare" in html and "nhplan compare" in md
    for stem in ("path", "energy_history", "homotopy_error"):
        assert (out / "figures" / f"{stem}.png").stat().st_size > 10000
        assert not (out / "figures" / f"{stem}.svg").exists()     # the formats it was given


def test_failures_do_not_stop_the_report(report):
    out, code = report
    assert code == 1                                         # a planner failed
    md = (out / "report.md").read_text()
    assert "| ipopt | not_verified |" in md and "| lji | converged |" in md
    assert "| sinusoid | solved |" in md
    assert "re-simulation" in md                             # the failure message is shown


def test_a_planner_that_does_not_apply_gets_a_row():
    pb = problem_from_dict({"model": "martinet", "horizon": 5, "start": [0, 0.2, 0],
                            "goal": [5.5, 0.1, 0.3], "initial_control": {"constant": [0.1, 0.1]}})
    entries = compare.run(pb, ["lji", "sinusoid"], log=lambda s: None)
    assert entries[1].status == "not_applicable" and "pfaff_darboux" in entries[1].message
    assert entries[0].result.success
    table = compare.markdown_table([compare.row(e, pb.model) for e in entries], pb.model)
    assert "| sinusoid | not_applicable |" in table


def test_solve_plot_writes_figures(tmp_path, capsys, monkeypatch):
    from _t2_reports import fewer_figures
    import workbench.cli as cli
    assert cli._formats(cli.parser().parse_args(["compare", "x.yaml"])) == ("png", "svg")
    fewer_figures(monkeypatch, "path", formats=("png", "svg"))   # all of them: report below
    assert main(["solve", str(SRC_PAPER), "--solver", "sinusoid", "--out", str(tmp_path),
                 "--plot", "--quiet"]) == 0
    assert (tmp_path / "figures" / "path.svg").exists()
    assert (tmp_path / "figures" / "path.png").exists()
    assert main(["solve", str(SRC_PAPER), "--plot"]) == 2
    assert "--plot: give --out DIR" in capsys.readouterr().err


def test_robot_snapshots_draw_the_declared_drawing_at_start_and_goal(results):
    """The last snapshot of a verified plan is the robot at the goal: the arm's polyline ends
    at the end effector of qd, turned by the goal's base angle phi (the drawing is in the
    inertial frame); the first starts the arm at q0."""
    from workbench.report.robot import polylines, snapshots, turn
    fig = snapshots(results, count=4)
    model, qd = results[0].problem.model, results[0].problem.qd
    goal = model.output_function(q=qd)
    arm_lines = [line for line in fig.axes[0].lines if len(line.get_xdata()) == 3]
    last = arm_lines[3]                                   # first planner, fourth instant
    want = turn(np.array([[float(goal["x_e"])], [float(goal["y_e"])]]), qd[0]).ravel()
    np.testing.assert_allclose(last.get_xydata()[-1], want, atol=1e-6)
    start = polylines(model, results[0].problem.q0)
    np.testing.assert_allclose(arm_lines[0].get_xydata().T, start[1][0], atol=1e-12)
    for ax, r in zip(fig.axes, results):
        assert [t.get_text() for t in ax.get_legend().get_texts()] == [r.solver, "goal"]


def test_report_md_renders_as_a_table(report):
    """Rendered by a Markdown library, the comparison table is a table with one column per
    label (an unescaped | in 'verified |q(T) - qd|' would split it)."""
    import markdown
    html = markdown.markdown((report[0] / "report.md").read_text(), extensions=["tables"])
    table = html[html.index("<table>"):html.index("</table>")]
    head = re.findall(r"<th[^>]*>(.*?)</th>", table)
    assert "verified |q(T) − qd|" in head and "largest |phi| [rad]" in head
    rows = re.findall(r"<tr>(.*?)</tr>", table, re.S)[1:]
    assert len(rows) == 3
    assert all(len(re.findall(r"<td[^>]*>", r)) == len(head) for r in rows)
