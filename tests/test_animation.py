"""Animations: a GIF and a filmstrip of the robot, drawn from the model's declared drawing.
Few frames and small GIFs: the properties are the frames' content and count, not the length."""

import base64
import io

import numpy as np
import pytest
from PIL import Image

from shared_plans import unicycle_plan
from workbench.cli import main
from workbench.report import animation
from workbench.report.robot import polylines

from conftest import ROOT
from _t2_reports import fewer_figures


@pytest.fixture(scope="module")
def plan():
    return unicycle_plan("ipopt")


def test_frames_start_at_the_start_and_end_at_the_goal(plan):
    model, pb = plan.problem.model, plan.problem
    shots = animation.frames(plan, 12)
    assert len(shots) == 12 and shots[0]["t"] == 0 and shots[-1]["t"] == pytest.approx(pb.T)
    for (got, _), (want, _) in zip(shots[0]["robot"], polylines(model, pb.q0)):
        np.testing.assert_allclose(got, want, atol=1e-14)
    for (got, _), (want, _) in zip(shots[-1]["robot"], polylines(model, pb.qd)):
        np.testing.assert_allclose(got, want, atol=1e-8)          # the verified end point
    assert shots[-1]["trace"].shape[1] == len(plan.verification.t)


def test_the_gif_has_its_frames_and_the_filmstrip_its_snapshots(plan):
    gif = Image.open(io.BytesIO(animation.gif(plan, count=3, size=(320, 240))))
    assert gif.format == "GIF" and gif.n_frames == 3 and gif.size == (320, 240)
    strip = Image.open(io.BytesIO(animation.filmstrip(plan, count=3)))
    assert strip.format == "PNG" and strip.width > 2.5 * strip.height      # side by side


def test_compare_embeds_the_animations(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(animation, "FRAMES", 2)          # the property is not the length
    monkeypatch.setattr(animation, "SNAPSHOTS", 2)
    fewer_figures(monkeypatch)         # the figures: tests/test_report.py
    out = tmp_path / "r"
    problem = ROOT / "problems" / "library" / "unicycle.yaml"
    assert main(["compare", str(problem), "--solvers", "ipopt,sinusoid", "--out", str(out),
                 "--animate", "--gif-size", "320x240"]) == 0
    html = (out / "report.html").read_text()
    assert html.count("data:image/gif;base64,") == 2
    for name in ("ipopt", "sinusoid"):                   # the embedded ones are the files
        gif = (out / "animation" / f"{name}.gif").read_bytes()
        assert base64.b64encode(gif).decode("ascii") in html
        assert Image.open(io.BytesIO(gif)).n_frames == 2
    strip = Image.open(out / "animation" / "sinusoid_filmstrip.png")
    assert strip.format == "PNG" and strip.width > strip.height        # two side by side
    assert "--animate" in next(l for l in capsys.readouterr().out.splitlines()
                               if "reproduce:" in l)


def test_animate_needs_an_output_folder(capsys):
    assert main(["solve", str(ROOT / "problems" / "src_paper.yaml"), "--animate"]) == 2
    assert "--animate: give --out DIR" in capsys.readouterr().err


def test_the_gif_size_is_an_option_of_solve(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(animation, "FRAMES", 2)
    monkeypatch.setattr(animation, "SNAPSHOTS", 2)       # the property is the GIF's size
    out = tmp_path / "run"
    assert main(["solve", str(ROOT / "problems" / "src_paper.yaml"), "--solver", "sinusoid",
                 "--out", str(out), "--animate", "--gif-size", "640x400", "--quiet"]) == 0
    gif = Image.open(out / "animation" / "sinusoid.gif")
    assert gif.size == (640, 400) and gif.n_frames == 2
    with pytest.raises(SystemExit) as stop:
        main(["solve", str(ROOT / "problems" / "src_paper.yaml"), "--gif-size", "12x5"])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert "--gif-size: expected WIDTHxHEIGHT" in err and len(err.strip().splitlines()) == 1
    assert main(["solve", str(ROOT / "problems" / "src_paper.yaml"), "--gif-size",
                 "640x400"]) == 2
    assert "add --animate" in capsys.readouterr().err
