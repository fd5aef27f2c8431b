"""Files and folders written whole or not at all.

A file goes through a temporary sibling and an atomic rename (:func:`write_atomic`).
A report is several files (tables, figures, HTML).  :func:`staged_folder` writes them into
a hidden sibling folder and renames it into place at the end, so a process killed or a
disk filled half way leaves the previous report (or nothing), never a mix; the hidden
folder of a killed run is removed by the next run.  Files the user put into the folder
(not in nhplan's manifest of it) move into the new report.
"""

from __future__ import annotations

import errno
import os
import re
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

from ..inputs.errors import InputError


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
        ours = sorted(str(p.relative_to(staged)) for p in staged.rglob("*") if p.is_file())
        (staged / MANIFEST).write_text("\n".join(ours) + "\n")
        if out.exists():
            _carry_over(out, staged)
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=parent))
            os.replace(out, old / "previous")
            os.replace(staged, out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(staged, out)
    except BaseException:
        shutil.rmtree(staged, ignore_errors=True)
        raise


MANIFEST = ".nhplan-files"
"""The list of the files nhplan wrote into an output folder (the others are the user's)."""


def _carry_over(old: Path, new: Path) -> None:
    """Move the files of ``old`` that nhplan did not write (by its manifest) into ``new``:
    a user's notes in a report folder survive the next report."""
    listed = old / MANIFEST
    ours = set(listed.read_text().split("\n")) if listed.is_file() else set()
    for path in sorted(old.rglob("*")):
        rel = path.relative_to(old)
        if path.is_file() and str(rel) not in ours and rel.name != MANIFEST \
                and not (new / rel).exists():
            (new / rel).parent.mkdir(parents=True, exist_ok=True)
            os.replace(path, new / rel)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_TEMPORARY = re.compile(r"^\..+\.[A-Za-z0-9_]{8}\.tmp$")
"""The names :func:`write_atomic_bytes` gives its temporary files."""


def remove_stale_temporaries(folder: Path) -> None:
    """Delete temporary files a killed run left in ``folder`` and its subfolders."""
    folder = Path(folder)
    if not folder.is_dir():
        return
    for path in [folder, *(p for p in folder.iterdir() if p.is_dir())]:
        for f in path.iterdir():
            if f.is_file() and _TEMPORARY.match(f.name):
                f.unlink(missing_ok=True)


@contextmanager
def output_errors(flag: str = "--out", path=None):
    """A failed write (full disk, permissions, a file too large) as one line naming the
    output (``path``, the name the user gave, where given), not a traceback; the writers
    have removed their temporary files."""
    try:
        yield
    except OSError as exc:
        what = {errno.ENOSPC: "the disk is full", errno.EFBIG: "the file is too large for "
                "this filesystem or a limit", errno.EACCES: "permission denied",
                errno.EROFS: "the filesystem is read-only"}.get(exc.errno, exc.strerror)
        raise InputError(f"{flag}: cannot write {path or exc.filename or 'the output'}: {what}; "
                         f"nothing is left half written") from None


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and an atomic rename."""
    write_atomic_bytes(Path(path), text.encode("utf-8"))


def write_atomic_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and an atomic rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)          # mkstemp creates 0600; honour the umask
        os.replace(tmp, path)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError) and exc.filename is None:    # say which file failed
            raise OSError(exc.errno, exc.strerror, str(path)) from None
        raise
