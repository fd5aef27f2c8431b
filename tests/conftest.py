import os
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
SRC_PAPER = ROOT / "problems" / "src_paper.yaml"


@pytest.fixture(scope="session")
def src_paper():
    from workbench import load_problem
    return load_problem(SRC_PAPER)


@pytest.fixture
def write_problem(tmp_path):
    """Write a problem YAML text to a file and return its path."""
    def write(text: str, name: str = "problem.yaml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path
    return write


os.environ.setdefault("MPLBACKEND", "Agg")
