"""Reading the files a user names: problem, settings, model, equivalence and result files.

One layer, so that every file meets the same checks before it is parsed:

* a regular file (a FIFO, a device such as /dev/zero or a folder is refused: no hang, no
  endless read) of at most :data:`MAX_BYTES`;
* UTF-8 text (a byte-order mark is accepted; anything else gets "not UTF-8 text");
* YAML through ``yaml.safe_load`` semantics only (no tags that build Python objects), with
  at most :data:`MAX_ALIASES` aliases, no alias to a node that contains it, and at most
  :data:`MAX_VALUES` values once aliases are expanded (a "billion laughs" file is refused,
  not expanded), and duplicate keys refused with both line numbers (YAML would keep the
  last silently);
* JSON likewise with duplicate keys refused, and nesting deeper than Python can parse
  reported as an error.

Every error is one line naming the file.

While :func:`record_reads` is active, every file read here (and every other input a
reader reports with :func:`report_read`, such as a run of a run database) is recorded by
the SHA-256 of its content: a sweep learns which files a task depends on, whatever their
kind, and reruns the task when one of them changes.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import stat
import sys
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path
from typing import Any, Iterator

import yaml

from .errors import ProblemError, shown_key

MAX_BYTES = 16 * 2 ** 20
MAX_ALIASES = 100
MAX_VALUES = 100_000
NAME_MAX = 255
"""The longest file or folder name (bytes of one path component), as Linux and macOS allow."""
PATH_MAX = 4096


def check_path(path: str | Path, where: str) -> None:
    """A path the user gave can name a file at all: no NUL character, no component longer
    than :data:`NAME_MAX` bytes, at most :data:`PATH_MAX` bytes in all (one line naming
    ``where``, before the file system says "File name too long")."""
    text = os.fspath(path) if isinstance(path, (str, os.PathLike)) else str(path)
    if "\0" in text:
        raise ProblemError(f"{where}: a file name cannot contain a NUL character")
    encoded = os.fsencode(text)
    if len(encoded) > PATH_MAX:
        raise ProblemError(f"{where}: a path of {len(encoded)} bytes; paths are limited to "
                           f"{PATH_MAX}")
    for part in encoded.split(b"/"):
        if len(part) > NAME_MAX:
            raise ProblemError(f"{where}: a file or folder name of {len(part)} bytes in the "
                               f"path; names are limited to {NAME_MAX} bytes")

_RECORDERS: ContextVar[tuple[dict, ...]] = ContextVar("nhplan_read_recorders", default=())


@contextmanager
def record_reads() -> Iterator[dict[str, str]]:
    """Record the inputs read while the block runs.

    Yields
    ------
    dict
        Filled while the block runs: label -> SHA-256 (hex) of the bytes read.  A file's
        label is the absolute form of the path its reader gave (``os.path.abspath``);
        other inputs carry the label their reader gives (:func:`report_read`).  A file
        read twice keeps the digest of its last read.

    Notes
    -----
    Recorders nest (each active one records every read) and belong to the current thread
    (or asyncio context).  A cache that serves a result without reading replays the reads of
    the load that filled it (:func:`replay_reads`), as ``workbench.models`` does.
    """
    reads: dict[str, str] = {}
    token = _RECORDERS.set(_RECORDERS.get() + (reads,))
    try:
        yield reads
    finally:
        _RECORDERS.reset(token)


def report_read(label: str, data: bytes | str) -> None:
    """Tell the active recorders (:func:`record_reads`) that ``data`` was read as ``label``.

    For inputs that are not read as whole files by this module: a run database reports the
    control of one run as ``PATH#ID`` (the database file itself grows while a sweep writes
    to it).  Text is hashed as UTF-8.  Costs nothing when no recorder is active.
    """
    recorders = _RECORDERS.get()
    if not recorders:
        return
    digest = hashlib.sha256(data.encode("utf-8") if isinstance(data, str) else data).hexdigest()
    for reads in recorders:
        reads[label] = digest


def replay_reads(reads: dict[str, str]) -> None:
    """Report reads recorded earlier (label -> digest) to the active recorders again: for a
    cache that serves a result without reading (:func:`workbench.models.load_model`)."""
    for recorder in _RECORDERS.get():
        recorder.update(reads)


def read_text(path: str | Path, where: str = "") -> str:
    """The UTF-8 text of a regular file of at most MAX_BYTES (its bytes are reported to the
    active :func:`record_reads`)."""
    label = where or str(path)[:200]
    check_path(path, label)
    path = Path(path)
    try:
        info = path.stat()
    except OSError as exc:
        raise ProblemError(f"{label}: cannot read {path}: {exc.strerror}") from None
    if not stat.S_ISREG(info.st_mode):
        raise ProblemError(f"{label}: {path} is not a regular file (a folder, pipe or device); "
                           f"name a file")
    if info.st_size > MAX_BYTES:
        raise ProblemError(f"{label}: {path} has {info.st_size} bytes; input files are limited "
                           f"to {MAX_BYTES} bytes")
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_BYTES + 1)
    except OSError as exc:
        raise ProblemError(f"{label}: cannot read {path}: {exc.strerror}") from None
    report_read(os.path.abspath(path), data)
    if len(data) > MAX_BYTES:
        raise ProblemError(f"{label}: {path} is larger than {MAX_BYTES} bytes")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ProblemError(f"{label}: {path} is not UTF-8 text (byte {exc.start}); save it "
                           f"as UTF-8") from None


def _safe_loader(parser: type) -> type:
    """The safe loader on ``parser`` (PyYAML's SafeLoader or libyaml's CSafeLoader) with an
    alias budget and duplicate keys refused.

    The aliases are checked on the composed node graph, where an alias is one more
    reference to a node (composing shares nodes, it does not expand them), so the checks
    are the same for either parser."""

    class Loader(parser):
        def get_single_node(self):
            node = super(Loader, self).get_single_node()
            if node is not None:
                _check_aliases(node)
                if _expanded_size(node) > MAX_VALUES:
                    raise yaml.YAMLError(f"the file expands to more than {MAX_VALUES} values "
                                         f"through its aliases")
            return node

        def construct_mapping(self, node, deep=False):
            seen = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue                  # "<<: *base": merged keys may be overridden
                key = self.construct_object(key_node, deep=True)
                try:
                    hash(key)
                except TypeError:
                    raise yaml.YAMLError(f"a mapping key on line "
                                         f"{key_node.start_mark.line + 1} is not a plain "
                                         f"value") from None
                if key in seen:
                    raise yaml.YAMLError(f"duplicate key {shown_key(key)} on lines {seen[key]} "
                                         f"and {key_node.start_mark.line + 1}; keep one")
                seen[key] = key_node.start_mark.line + 1
            return super(Loader, self).construct_mapping(node, deep)

    return Loader


_Loader = _safe_loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader))
"""libyaml's parser where PyYAML was built with it (six times faster than the pure-Python
one on nhplan's files, the checks included), else PyYAML's own; both refuse the same control characters."""


def _children(node) -> list:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def _check_aliases(root) -> None:
    """At most :data:`MAX_ALIASES` references to an already composed node, and none to a
    node that contains the reference (a cycle), by a depth-first walk in document order
    (iterative: the nesting depth is the parser's to limit)."""
    aliases, done, open_nodes = 0, set(), {id(root)}
    stack = [(root, iter(_children(root)))]
    while stack:
        parent, children = stack[-1]
        child = next(children, None)
        if child is None:
            stack.pop()
            open_nodes.discard(id(parent))
            done.add(id(parent))
            continue
        line = parent.start_mark.line + 1
        if id(child) in open_nodes:
            raise yaml.YAMLError(f"an alias in the value on line {line} refers to a value that "
                                 f"contains it (line {child.start_mark.line + 1})")
        if id(child) in done:
            aliases += 1
            if aliases > MAX_ALIASES:
                raise yaml.YAMLError(f"more than {MAX_ALIASES} aliases (the value on line "
                                     f"{line}); write the values out")
            continue
        open_nodes.add(id(child))
        stack.append((child, iter(_children(child))))


def _expanded_size(node) -> int:
    """The number of values the node graph stands for with every alias expanded (shared
    nodes counted once per use), computed without expanding it."""
    memo = {}

    def size(n) -> int:
        if id(n) in memo:
            return memo[id(n)]
        if isinstance(n, yaml.SequenceNode):
            total = 1 + sum(size(c) for c in n.value)
        elif isinstance(n, yaml.MappingNode):
            total = 1 + sum(size(k) + size(v) for k, v in n.value)
        else:
            total = 1
        memo[id(n)] = total
        return total
    return size(node)


def read_yaml(path: str | Path, where: str = "") -> Any:
    """Read a YAML file safely; errors name the file."""
    return parse_yaml(read_text(path, where), str(path))


def parse_yaml(text: str, label: str) -> Any:
    """YAML text to Python values, with the limits of :class:`_Loader`; errors name ``label``."""
    loader = None
    try:
        loader = _Loader(text)            # either parser refuses control characters
        return loader.get_single_data()
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        reason = _without_content(str(getattr(exc, "problem", None) or exc).splitlines()[0][:200])
        raise ProblemError(f"{label}: not valid YAML{at}: {reason}") from None
    except ValueError as exc:        # an integer beyond Python's digit limit for int(str)
        if "digits" not in str(exc):
            raise
        raise ProblemError(f"{label}: an integer of more than {sys.get_int_max_str_digits()} "
                           f"digits; numbers are limited far below that (write 1e300 or less)"
                           ) from None
    except RecursionError:
        raise ProblemError(f"{label}: the YAML nests too deeply (or refers to itself)") from None
    finally:
        if loader is not None:
            loader.dispose()


def _without_content(reason: str) -> str:
    """A YAML parser's complaint without the text it quotes from the file (our own messages
    show keys only through :func:`~workbench.inputs.errors.shown_key`)."""
    if reason.startswith(("duplicate key ", "more than ", "the alias ", "the file expands",
                          "a mapping key")):
        return reason
    return re.sub(r"'(?:[^'\\]|\\.)*'|\"(?:[^\"\\]|\\.)*\"", "(…)", reason)


def read_json(path: str | Path, where: str = "") -> Any:
    """Read a JSON file (a result file) safely: duplicate keys and deep nesting refused."""
    text = read_text(path, where)

    def pairs(items):
        out = {}
        for k, v in items:
            if k in out:
                raise ValueError(f"duplicate key {shown_key(k)}")
            out[k] = v
        return out

    try:
        return json.loads(text, object_pairs_hook=pairs)
    except RecursionError:
        raise ProblemError(f"{where or path}: the JSON nests too deeply") from None
    except ValueError as exc:
        text = str(exc)
        if "digits" in text:
            text = "an integer of too many digits"
        raise ProblemError(f"{where or path}: not valid JSON: {text[:200]}") from None
