"""The model library and model files: the systems a problem file may name.

A problem names a library model (``model: {name: unicycle}``) or a model file of its own
(``model: {file: my_robot.yaml}``); both are read by :mod:`workbench.models.files`.  The
library is the folder ``workbench/library/models`` (package data), one file per model.
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

from ..inputs.errors import ModelError
from ..inputs.reading import record_reads, replay_reads
from ..inputs.validation import did_you_mean
from .base import ControlAffineSystem, from_pfaffian
from .feedback import Feedback, identity
from .files import load_model_file

LIBRARY = Path(__file__).resolve().parent.parent / "library" / "models"


ROBOTS = LIBRARY.parent / "robots"


def library() -> dict[str, Path]:
    """Library model name -> its file: model files, and the spatial robots' URDFs."""
    found = {p.stem: p for p in sorted(LIBRARY.glob("*.yaml"))}
    found.update({p.stem: p for p in sorted(ROBOTS.glob("*.urdf"))})
    return found


@lru_cache(maxsize=64)
def _load(path: str, stamp: float) -> tuple[ControlAffineSystem, dict]:
    with record_reads() as reads:
        return load_model_file(path, build_model), reads


@lru_cache(maxsize=64)
def _load_urdf(path: str, stamp: float, options: str) -> tuple[ControlAffineSystem, dict]:
    from .urdf import load_urdf_model
    with record_reads() as reads:
        return load_urdf_model(path, json.loads(options)), reads


def _served(loaded: tuple[ControlAffineSystem, dict]) -> ControlAffineSystem:
    """The cached model, its files reported as read (so content keys see them)."""
    model, reads = loaded
    replay_reads(reads)
    return model


@lru_cache(maxsize=64)
def _load_spatial(path: str, stamp: float, options: str) -> tuple[ControlAffineSystem, dict]:
    from .urdf_spatial import load_spatial_urdf
    with record_reads() as reads:
        return load_spatial_urdf(path, {"urdf": path, **json.loads(options)}), reads


def load_model(path: str | Path, urdf_options: dict | None = None) -> ControlAffineSystem:
    """The system of a model file, or of a URDF (``*.urdf``, with ``urdf_options``: base,
    momentum, plane, end_effector for a planar robot, see :mod:`workbench.models.urdf`;
    ``spatial: true`` and base, momentum, end_effector for a spatial one, see
    :mod:`workbench.models.urdf_spatial`); cached while the file is unchanged."""
    path = Path(path).resolve()
    try:
        stamp = path.stat().st_mtime
    except OSError as exc:
        raise ModelError(f"cannot read the model file {path}: {exc.strerror}") from None
    if urdf_options and urdf_options.get("spatial") is not None:
        options = dict(urdf_options)
        if options.pop("spatial") is not True:
            raise ModelError("spatial: expected true (a spatial robot) or leave it out (a "
                             "planar one)")
        return _served(_load_spatial(str(path), stamp, json.dumps(options, sort_keys=True,
                                                                  default=str)))
    if path.suffix.lower() == ".urdf" or urdf_options is not None:
        return _served(_load_urdf(str(path), stamp, json.dumps(urdf_options or {},
                                                               sort_keys=True, default=str)))
    return _served(_load(str(path), stamp))


def build_model(name: str, parameters: dict | None = None) -> ControlAffineSystem:
    """A library model, with parameter overrides."""
    models = library()
    if not isinstance(name, str) or name not in models:
        raise ModelError(f"unknown model {name!r} (known: {', '.join(models)})"
                         f"{did_you_mean(name, models)}")
    path = models[name]
    model = load_model(path, {"spatial": True} if path.parent == ROBOTS else None)
    return model.with_parameters(parameters) if parameters else model


def feedback_to(model: ControlAffineSystem, target: str) -> Feedback | None:
    """The feedback ``model`` declares to the system named ``target`` (identity for the
    system itself), or None."""
    if model.name == target:
        return identity(model)
    return model.feedbacks.get(target)


__all__ = ["ControlAffineSystem", "Feedback", "from_pfaffian", "library", "load_model",
           "build_model", "feedback_to"]
