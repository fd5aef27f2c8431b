import os
from pathlib import Path

# One BLAS thread per test process, as the command line picks (cli._one_blas_thread): the
# suite runs one process per core (pytest-xdist), and idle OpenBLAS threads only spin on
# nhplan's small matrices.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import matplotlib  # noqa: E402
import pytest  # noqa: E402

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
SRC_PAPER = ROOT / "problems" / "src_paper.yaml"


def paper_text() -> str:
    """src_paper.yaml with its settings files as absolute paths, to copy elsewhere."""
    return SRC_PAPER.read_text().replace("../configs/", f"{ROOT / 'configs'}/")


@pytest.fixture(autouse=True)
def _close_figures():
    """Every figure a test drew closed after it (pyplot keeps them: memory, and its warning
    past 20 open figures)."""
    yield
    import sys
    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")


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
