"""docs/tutorial.md runs: its Python blocks in one namespace, the nhplan lines of its bash
blocks through the command line, in a scratch folder that sees the repository's folders."""

from conftest import ROOT
from helpers import BLOCK, run_doc


def test_the_tutorial_runs(tmp_path, capsys, monkeypatch):
    import workbench.cli as cli
    monkeypatch.setattr(cli, "_formats", lambda args: ("png",))   # SVG: tests/test_report.py
    blocks = BLOCK.findall((ROOT / "docs" / "tutorial.md").read_text())
    assert sum(kind == "python" for kind, _ in blocks) >= 5
    run_doc("tutorial.md", tmp_path, ("problems", "configs", "workbench"))
    assert (tmp_path / "report" / "report.html").exists()
    assert (tmp_path / "run" / "figures" / "path.png").exists()
