"""docs/tutorial.md runs: its Python blocks in one namespace, the nhplan lines of its bash
blocks through the command line, in a scratch folder that sees the repository's folders."""

from conftest import ROOT
from _t2_reports import fewer_figures
from helpers import BLOCK, run_doc


def test_the_tutorial_runs(tmp_path, capsys, monkeypatch):
    """The figures: only the one read here, as PNG (what each figure shows, and the SVGs,
    are tests/test_report.py's)."""
    fewer_figures(monkeypatch, "path")
    blocks = BLOCK.findall((ROOT / "docs" / "tutorial.md").read_text())
    assert sum(kind == "python" for kind, _ in blocks) >= 5
    run_doc("tutorial.md", tmp_path, ("problems", "configs", "workbench"))
    assert (tmp_path / "report" / "report.html").exists()
    assert (tmp_path / "report" / "figures" / "path.png").exists()
    assert (tmp_path / "run" / "figures" / "path.png").exists()
