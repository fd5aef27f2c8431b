"""CasADi functions as compiled C, with an on-disk cache keyed by content.

CasADi evaluates its functions on a virtual machine; the same functions generated as C and
compiled by the system's compiler run several times faster.  An NLP solver's functions (the
objective, constraints, their gradient, Jacobian and Hessian of the Lagrangian) are what
``solver.generate_dependencies("name.c")`` writes; compiled to ``name.so``,
``casadi.nlpsol(name, plugin, "path/name.so", options)`` evaluates them from the library
(:func:`nlp_solver`).

The cache (:func:`shared_library`): one file ``NAME-KEY.so`` per key, KEY the SHA-256 of the
generated C source, the compiler command and flags and CasADi's version, so the compile is
paid once per model and settings, by any process; beside it ``NAME-KEY.so.sha256`` holds the
digest of the key and the library's bytes, and a library that does not match it (a truncated
or corrupt file, another key's library) is compiled again rather than loaded.  The compiler
writes to a temporary name and the file is renamed into place, so two processes compiling
the same library (sweep workers) never see half a file.  The folder is ``$NHPLAN_CACHE``, else
``~/.cache/nhplan/compiled``; a folder that cannot be written, a missing compiler or a
failed compile give plain evaluation and a warning, never an error.
"""

from __future__ import annotations

import hashlib
import os
import shlex
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from ..storage.writing import write_atomic

OPTIMISATION = "-O1"
"""The compiler's optimisation level, chosen by measuring (CPU seconds of gcc 12 on this
2-core machine; IPOPT's solve from the library, plain evaluation in brackets):

=================================  ===========  ===========  ===========
problem                            -O0          -O1          -O2
=================================  ===========  ===========  ===========
src_paper, N = 100 (0.15 s plain)  0.5 / 0.05   1.0 / 0.02   1.7 / 0.01
reorient_arm3, N = 50 (30 s plain) 12.8 / 5.9   45.8 / 2.2   78.5 / 1.5
=================================  ===========  ===========  ===========

(compile / solve).  The compile is paid once per model and settings, by every later run and
process (the cache); -O1 solves 2.7 times faster than -O0 on the large model for 3.6 times
the compile, -O2 only 1.5 times faster again for 1.7 times the compile."""

FLAGS = (OPTIMISATION, "-fPIC", "-shared")


@dataclass(frozen=True)
class Library:
    """A compiled shared library, or why there is none.

    Attributes
    ----------
    path : Path or None
        The library, its bytes checked against their digest; None: evaluate plainly.
    key : str
        SHA-256 of the C source, the compiler command and flags and CasADi's version.
    compiled : bool
        Whether this call ran the compiler (False: found in the cache).
    seconds : float
        Code generation, hashing and (on a cache miss) compiling.
    warning : str or None
        Why there is no library (plain evaluation), None if there is one.
    """
    path: Path | None
    key: str
    compiled: bool
    seconds: float
    warning: str | None = None


def cache_folder() -> Path:
    """``$NHPLAN_CACHE``, else ``~/.cache/nhplan/compiled``."""
    chosen = os.environ.get("NHPLAN_CACHE")
    return Path(chosen).expanduser() if chosen else Path.home() / ".cache" / "nhplan" / "compiled"


def compiler_command(flags=FLAGS) -> list[str]:
    """The compiler (``$CC``, else ``cc``) and its flags."""
    return shlex.split(os.environ.get("CC", "cc")) + list(flags)


def generated_source(function: ca.Function, name: str) -> str:
    """The C code of ``function``'s dependencies (an NLP solver's oracle and the derivative
    functions built from it), as ``function.generate_dependencies(name + ".c")`` writes it,
    but into a temporary folder rather than the working directory; a function without
    dependencies, its own code."""
    generator = ca.CodeGenerator(f"{name}.c")
    try:
        parts = [function.oracle()] + [function.get_function(dependency)
                                       for dependency in function.get_function()]
    except RuntimeError:                        # no oracle: a function of its own
        parts = [function]
    for part in parts:
        generator.add(part)
    with tempfile.TemporaryDirectory(prefix="nhplan-codegen-") as folder:
        return Path(generator.generate(folder + os.sep)).read_text()


def content_key(source: str, command: list[str]) -> str:
    """SHA-256 of the source, the compiler command and CasADi's version."""
    text = "\0".join([source, " ".join(command), ca.__version__])
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def library_digest(path: Path, key: str) -> str:
    """SHA-256 of the key and the library's bytes: binds the bytes to the name, so neither
    a damaged file nor another key's library renamed into place passes."""
    return hashlib.sha256(key.encode("ascii") + path.read_bytes()).hexdigest()


def _cached(library: Path, key: str) -> bool:
    """The library exists and its key and bytes match the digest stored beside it."""
    stamp = library.with_name(library.name + ".sha256")
    try:
        return library.is_file() and stamp.read_text().strip() == library_digest(library, key)
    except OSError:
        return False


STALE_SECONDS = 86400.0
"""A temporary file older than this was left by a killed compile."""


def _remove_stale(folder: Path) -> None:
    """Remove the temporary files of compiles killed half way (a day old or more)."""
    now = time.time()
    for partial in folder.glob(".*.so.*.tmp"):
        try:
            if now - partial.stat().st_mtime > STALE_SECONDS:
                partial.unlink()
        except OSError:
            pass


def shared_library(function: ca.Function, name: str = "nhplan", flags=FLAGS,
                   folder: Path | None = None) -> Library:
    """``function``'s code as a shared library from the cache, compiled on a miss.

    Parameters
    ----------
    function : casadi.Function
        An NLP solver (its dependencies are compiled, :func:`generated_source`) or a function.
    name : str
        The file names' prefix (letters, digits, underscores).
    flags : sequence of str
        The compiler flags; part of the key.
    folder : Path, optional
        The cache folder; default :func:`cache_folder`.
    """
    t0 = time.perf_counter()
    command = compiler_command(flags)
    source = generated_source(function, name)
    key = content_key(source, command)
    folder = Path(folder) if folder is not None else cache_folder()
    library = folder / f"{name}-{key}.so"

    def plain(why: str) -> Library:
        return Library(None, key, False, time.perf_counter() - t0,
                       f"compiled functions: {why}; evaluated plainly instead")

    if _cached(library, key):
        return Library(library, key, False, time.perf_counter() - t0)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        _remove_stale(folder)
        fd, partial = tempfile.mkstemp(dir=folder, prefix=f".{library.name}.", suffix=".tmp")
        os.close(fd)
    except OSError as exc:
        return plain(f"the cache folder {folder} cannot be written ({exc.strerror or exc}); "
                     f"set NHPLAN_CACHE to a writable folder")
    try:
        with tempfile.TemporaryDirectory(prefix="nhplan-cc-") as scratch:
            c_file = Path(scratch) / f"{name}.c"
            c_file.write_text(source)
            try:
                run = subprocess.run(command + [str(c_file), "-o", partial, "-lm"],
                                     capture_output=True, text=True, check=False)
            except OSError as exc:
                return plain(f"the compiler {command[0]!r} cannot be run ({exc.strerror or exc}); "
                             f"install a C compiler or set CC")
        if run.returncode != 0:
            lines = run.stderr.strip().splitlines() or ["no message"]
            first = next((line for line in lines if "error" in line), lines[-1]).strip()
            return plain(f"{' '.join(command)} failed: {first[:200]}")
        partial_path = Path(partial)
        os.chmod(partial_path, 0o644)
        write_atomic(library.with_name(library.name + ".sha256"),
                     library_digest(partial_path, key) + "\n")
        os.replace(partial_path, library)
    except OSError as exc:
        return plain(f"the cache folder {folder} cannot be written ({exc.strerror or exc}); "
                     f"set NHPLAN_CACHE to a writable folder")
    finally:
        if os.path.exists(partial):
            os.unlink(partial)
    return Library(library, key, True, time.perf_counter() - t0)


def nlp_solver(plain: ca.Function, name: str, plugin: str, options: dict,
               folder: Path | None = None) -> tuple[ca.Function, dict]:
    """The NLP solver ``plain`` with its functions evaluated from a compiled library.

    Returns the solver (``plain`` itself where there is no library) and a note for the
    result: ``compiled`` (whether the library is used), ``built`` (whether this call
    compiled it), ``seconds`` (generation, hashing, compiling), ``key``, ``library``, and
    ``warning`` when the functions are evaluated plainly.
    """
    library = shared_library(plain, name, folder=folder)
    note = {"compiled": False, "built": library.compiled, "seconds": library.seconds,
            "key": library.key, "library": None if library.path is None else str(library.path)}
    if library.path is None:
        return plain, {**note, "warning": library.warning}
    try:
        solver = ca.nlpsol(name, plugin, str(library.path), options)
    except RuntimeError as exc:
        last = (str(exc).strip().splitlines() or ["no message"])[-1][:200]
        return plain, {**note, "warning": f"compiled functions: {library.path} does not load "
                                          f"({last}); evaluated plainly instead"}
    return solver, {**note, "compiled": True}
