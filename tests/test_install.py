"""A non-editable install carries the model library and equivalence files (package data)."""

import os
import shutil
import subprocess
import sys

from conftest import ROOT

SMOKE = """
import workbench, pathlib, sys
from workbench import load_problem, solve
from workbench.models import library, build_model
from workbench.analysis.equivalence import builtin_equivalence_files
assert pathlib.Path(workbench.__file__).is_relative_to(sys.argv[1]), workbench.__file__
assert len(library()) >= 12 and all(build_model(n).n for n in library())
assert len(builtin_equivalence_files()) == 5
pathlib.Path("p.yaml").write_text("model: unicycle\\nhorizon: 10\\nstart: [0, 0, 0]\\n"
    "goal: [1, 0.5, 0]\\ninitial_control: {constant: [0.1, 0.05]}\\nsolver: ipopt\\n")
r = solve(load_problem("p.yaml"))
assert r.success and r.endpoint_error < 1e-8
print("ok", len(library()))
"""


def test_a_wheel_install_runs_outside_the_source_tree(tmp_path):
    target, source = tmp_path / "site", tmp_path / "source"
    # build from a copy, so that the build leaves nothing in the working tree
    shutil.copytree(ROOT / "workbench", source / "workbench",
                    ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, source / name)
    try:                       # a local build where setuptools can build wheels, else pip's
        import setuptools, wheel  # noqa: F401, E401
        isolation = ["--no-build-isolation"]
    except ImportError:
        isolation = []
    build = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                            *isolation, "--target", str(target), str(source)], cwd=tmp_path,
                           capture_output=True, text=True)
    assert build.returncode == 0, build.stderr[-2000:]
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = dict(os.environ, PYTHONPATH=str(target))
    out = subprocess.run([sys.executable, "-c", SMOKE, str(target)], cwd=work, env=env,
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.startswith("ok")
