"""Small models with closed-form answers, built the same way as the shipped ones."""

import os
import re
import shlex
from pathlib import Path

import casadi as ca
import numpy as np

from workbench import controls
from workbench.models.base import ControlAffineSystem, symbols
from workbench.problem.task import Problem


def double_integrator() -> ControlAffineSystem:
    """x' = v, v' = u: the minimum of int u^2 from (0, 0) to (1, 0) in T = 1 is 12."""
    q = symbols(("x", "v"))
    u = symbols(("a",))
    return ControlAffineSystem("double_integrator", q, u, ca.vertcat(q[1], 0),
                               ca.SX(np.array([[0.0], [1.0]])), ("x", "v"), ("a",))


def problem_for(model, q0, qd, T, u0, solver="ipopt", settings=None, tolerance=1e-8):
    return Problem(model.name, "", model, float(T), np.asarray(q0, float), np.asarray(qd, float),
                   controls.fourier(T, u0), tolerance, 1e-8, solver, {solver: settings or {}})


ROOT = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r"```(python|bash)\n(.*?)```", re.S)


def run_doc(name: str, folder, shared=("problems", "configs")) -> dict:
    """Run docs/NAME in ``folder`` (which sees the repository's ``shared`` folders): its
    Python blocks in one namespace, returned, and the nhplan lines of its bash blocks
    through the command line, each of which must exit 0."""
    from workbench.cli import main
    for item in shared:
        (folder / item).symlink_to(ROOT / item)
    here = os.getcwd()
    os.chdir(folder)
    try:
        namespace = {}
        for kind, code in BLOCK.findall((ROOT / "docs" / name).read_text()):
            if kind == "python":
                exec(compile(code, name, "exec"), namespace)
                continue
            for line in code.splitlines():
                if line.startswith("nhplan "):
                    assert main(shlex.split(line)[1:]) == 0, line
    finally:
        os.chdir(here)
    return namespace


def run_here(capsys, *args):
    """The command line's entry point in this process, as a finished process would report
    it: its exit code, stdout and stderr."""
    from types import SimpleNamespace
    from workbench.cli import main
    code = main(list(map(str, args)))
    out, err = capsys.readouterr()
    return SimpleNamespace(returncode=code, stdout=out, stderr=err)
