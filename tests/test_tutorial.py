"""docs/tutorial.md runs: its Python blocks in one namespace, the nhplan lines of its bash
blocks through the command line, in a scratch folder that sees the repository's folders."""

import os
import re
import shlex

from workbench.cli import main

from conftest import ROOT

BLOCK = re.compile(r"```(python|bash)\n(.*?)```", re.S)


def test_the_tutorial_runs(tmp_path, capsys):
    for name in ("problems", "configs", "workbench"):
        (tmp_path / name).symlink_to(ROOT / name)
    here = os.getcwd()
    os.chdir(tmp_path)
    try:
        namespace = {}
        blocks = BLOCK.findall((ROOT / "docs" / "tutorial.md").read_text())
        assert sum(kind == "python" for kind, _ in blocks) >= 5
        for kind, code in blocks:
            if kind == "python":
                exec(compile(code, "tutorial.md", "exec"), namespace)
                continue
            for line in code.splitlines():
                if line.startswith("nhplan "):
                    assert main(shlex.split(line)[1:]) == 0, line
    finally:
        os.chdir(here)
    assert (tmp_path / "report" / "report.html").exists()
    assert (tmp_path / "run" / "figures" / "path.png").exists()
