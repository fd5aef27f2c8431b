"""Output folders written whole or not at all.

A report is several files (tables, figures, HTML).  :func:`staged_folder` writes them into
a hidden sibling folder and renames it into place at the end, so a process killed or a
disk filled half way leaves the previous report (or nothing), never a mix; the hidden
folder of a killed run is removed by the next run.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

from .errors import InputError


def check_replaceable(out: Path, marker: str, flag: str = "--out") -> None:
    """``out`` may be replaced: absent, empty, or an earlier output holding ``marker``."""
    if not out.exists():
        return
    if not out.is_dir():
        raise InputError(f"{flag}: {out} exists and is not a folder; name a folder")
    if any(out.iterdir()) and not (out / marker).is_file():
        raise InputError(f"{flag}: {out} holds other files (no {marker} of an earlier "
                         f"report); name a new or empty folder")


@contextmanager
def staged_folder(out: str | Path, marker: str, flag: str = "--out"):
    """Yield a temporary folder; on success it replaces ``out`` in one rename."""
    out = Path(out)
    check_replaceable(out, marker, flag)
    parent = out.resolve().parent
    parent.mkdir(parents=True, exist_ok=True)
    for stale in parent.glob(f".{out.name}.partial-*"):     # left by a killed run
        shutil.rmtree(stale, ignore_errors=True)
    staged = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=parent))
    try:
        yield staged
        os.chmod(staged, 0o777 & ~_umask())
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=parent))
            os.replace(out, old / "previous")
            os.replace(staged, out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(staged, out)
    except BaseException:
        shutil.rmtree(staged, ignore_errors=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
