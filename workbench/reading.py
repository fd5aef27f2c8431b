"""Reading the YAML files a user names (problem, settings, model, equivalence files).

YAML goes through ``yaml.safe_load`` only: no tags that build Python objects, no code.
Every error names the file and, where the parser knows it, the line and column.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from .errors import ProblemError


def read_yaml(path: str | Path, where: str = "") -> Any:
    """Read a YAML file safely; errors name the file."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ProblemError(f"{where or path}: cannot read {path}: {exc.strerror}") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        raise ProblemError(f"{path}: not valid YAML{at}: {getattr(exc, 'problem', exc)}") from None
