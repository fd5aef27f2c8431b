"""Perturbation files: what a real robot does differently from the nominal model, seeded.

::

    seed: 1                                   # the draws are a function of the seed alone
    draws: 200                                # Monte-Carlo runs (nhplan track --draws overrides)
    parameters:                               # any model parameter (URDF masses included)
      m1: {normal: 0.05, relative: true}      # sigma, as a fraction of the nominal value
      m2: {uniform: 0.05, relative: true}     # half-width of a uniform draw
      p: {normal: 0.001}                      # absolute sigma
    initial_state: {normal: 1e-3}             # sigma for every state, or a mapping by name
    control_noise: {normal: 1e-4}             # added to the command at every sample
    saturation: {dtheta1: 0.3}                # |u_j| <= s_j (actuator limits)
    delay: 0.05                               # the plant acts on commands this late [s]

Draw k uses ``numpy.random.default_rng([seed, k])``, so a draw does not depend on how many
were made before it (a Monte-Carlo run can be resumed or split across workers).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..inputs.errors import ProblemError
from ..inputs.reading import read_yaml
from ..inputs.validation import boolean, check_keys, int_between, nonnegative_number

KEYS = ("seed", "draws", "parameters", "initial_state", "control_noise", "saturation",
        "delay")


@dataclass(frozen=True)
class Spread:
    """A zero-mean distribution: ``normal`` (scale = sigma) or ``uniform`` (half-width)."""
    kind: str
    scale: float
    relative: bool = False

    def draw(self, rng: np.random.Generator, nominal: float = 1.0, size=None):
        s = self.scale * (abs(nominal) if self.relative else 1.0)
        if self.kind == "normal":
            return rng.normal(0.0, s, size)
        return rng.uniform(-s, s, size)


@dataclass(frozen=True)
class Perturbation:
    """A validated perturbation file (all parts optional: the empty one is the nominal)."""
    seed: int = 0
    draws: int = 100
    parameters: Mapping[str, Spread] = field(default_factory=dict)
    initial_state: Mapping[str, Spread] = field(default_factory=dict)
    control_noise: Spread | None = None
    saturation: Mapping[str, float] = field(default_factory=dict)
    delay: float = 0.0

    def draw(self, k: int, model) -> "Draw":
        """Draw k: perturbed parameter values, initial-state offset, noise generator."""
        rng = np.random.default_rng([self.seed, k])
        values = {name: value + spread.draw(rng, value)
                  for name, spread in self.parameters.items()
                  for value in [model.parameter_values[name]]}
        offset = np.array([self.initial_state[n].draw(rng) if n in self.initial_state else 0.0
                           for n in model.state_names])
        return Draw(k, values, offset, rng)


@dataclass
class Draw:
    index: int
    parameters: dict
    initial_offset: np.ndarray
    rng: np.random.Generator


def _spread(value: Any, where: str) -> Spread:
    data = check_keys(value, ("normal", "uniform", "relative"), where)
    kinds = [k for k in ("normal", "uniform") if k in data]
    if len(kinds) != 1:
        raise ProblemError(f"{where}: give one of normal (sigma) or uniform (half-width)")
    return Spread(kinds[0], nonnegative_number(data[kinds[0]], f"{where}.{kinds[0]}"),
                  boolean(data.get("relative", False), f"{where}.relative"))


def perturbation_from_dict(data: Any, model, where: str = "perturbation") -> Perturbation:
    """Validate a perturbation mapping against ``model`` (names checked, did-you-mean)."""
    if data is None:
        return Perturbation()
    check_keys(data, KEYS, where)
    seed = int_between(0, 2 ** 32 - 1)(data.get("seed", 0), f"{where}.seed")
    draws = int_between(1, 100000)(data.get("draws", 100), f"{where}.draws")
    given = check_keys(data.get("parameters") or {}, model.parameter_values,
                       f"{where}.parameters")
    params = {name: _spread(spec, f"{where}.parameters.{name}") for name, spec in given.items()}
    state = data.get("initial_state") or {}
    if isinstance(state, Mapping) and set(state) <= {"normal", "uniform", "relative"}:
        one = _spread(state, f"{where}.initial_state") if state else None
        initial = {n: one for n in model.state_names} if one else {}
    else:
        check_keys(state, model.state_names, f"{where}.initial_state")
        initial = {n: _spread(s, f"{where}.initial_state.{n}") for n, s in state.items()}
    noise = data.get("control_noise")
    noise = None if noise is None else _spread(noise, f"{where}.control_noise")
    limits = check_keys(data.get("saturation") or {}, model.control_names,
                        f"{where}.saturation")
    saturation = {name: nonnegative_number(limit, f"{where}.saturation.{name}")
                  for name, limit in limits.items()}
    delay = nonnegative_number(data.get("delay", 0.0), f"{where}.delay")
    return Perturbation(seed, draws, params, initial, noise, saturation, delay)


def load_perturbation(path: str | Path, model) -> Perturbation:
    """Read and validate a perturbation file."""
    return perturbation_from_dict(read_yaml(Path(path)), model, str(path))
