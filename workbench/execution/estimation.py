"""An estimate of the model's parameter error from the measured states, for the closed loop.

Over one sample interval the controller predicts the plant from the state it measured,
x_k, with the command it sent and the parameters it believes, p_hat; to first order in the
parameter error

    x_k+1 = F(x_k, u; p_hat) + S_k (p - p_hat),      S_k = dF/dp (forward sensitivities),

so every measurement gives the residual r_k = x_k+1 - F(x_k, u; p_hat) and a linear
equation for the error dp = p - p_nominal: S_k dp = r_k + S_k dp_hat.  The estimate is the
least-squares dp over the residuals seen so far (recursive least squares: an extended
Kalman filter for constant parameters without process noise), in the units of the
parameters (dp / |p|), with a small ridge relative to the information gathered: parameter
combinations the motion cannot tell apart (scaling every mass of a free-floating robot
changes nothing) stay at zero instead of taking any value.  The prediction is the model's,
not the plant's: the controller does not know the noise, the saturation or the delay.
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from .plant import BIG, plant_segment

RIDGE = 1e-6


class ParameterEstimate:
    """Recursive least squares of dp / scale from residuals r = S dp (module docstring)."""

    def __init__(self, count: int):
        self.information = np.zeros((count, count))
        self.moment = np.zeros(count)
        self.value = np.zeros(count)

    def update(self, S: np.ndarray, residual: np.ndarray) -> np.ndarray:
        """Add one equation S dp = residual (shapes (n, k) and (n,)); the new estimate."""
        self.information += S.T @ S
        self.moment += S.T @ residual
        count = len(self.value)
        ridge = RIDGE * np.trace(self.information) / max(count, 1)
        if ridge > 0:
            self.value = np.linalg.solve(self.information + ridge * np.eye(count), self.moment)
        return self.value


@lru_cache(maxsize=16)
def _prediction(model, control_fn: ca.Function, tol: float, chosen: tuple[int, ...]):
    """(x, p) -> (x_end, dx_end/dx, dx_end/dp_chosen) over one segment of the plant's
    integrator (:func:`.plant.plant_segment`; p its inputs), by CVODES' sensitivities."""
    F = plant_segment(model, control_fn, tol)
    q, energy = ca.MX.sym("q", model.n), ca.MX.sym("energy")
    front = ca.MX.sym("front", F.size1_in("p") - model.params.numel())
    params = [ca.MX.sym(f"p{i}") for i in range(model.params.numel())]
    end = F(x0=ca.vertcat(q, energy), p=ca.vertcat(front, *params))["xf"][:model.n]
    Jp = ca.horzcat(*[ca.jacobian(end, params[i]) for i in chosen]) if chosen else \
        ca.MX(model.n, 0)
    return ca.Function("prediction", [ca.vertcat(q, energy), ca.vertcat(front, *params)],
                       [end, ca.jacobian(end, q), Jp])


class Estimator:
    """The one-sample prediction and the estimate of the ``names`` parameters' error.

    Call :meth:`measure` at every sample time with the measured state, and
    :meth:`predict` on every segment of the interval that follows, with the plant
    integrator's inputs as the controller knows them."""

    def __init__(self, model, names: tuple[str, ...], scale: np.ndarray, tol: float):
        every = list(model.parameter_values)
        self.model, self.scale, self.tol = model, np.asarray(scale, float), tol
        self.chosen = tuple(every.index(name) for name in names)
        self.nominal = np.array([float(v) for v in model.parameter_values.values()])
        self.least_squares = ParameterEstimate(len(names))
        self.x = self.S = None

    @property
    def value(self) -> np.ndarray:
        """The estimated error dp / scale of the chosen parameters."""
        return self.least_squares.value

    def parameters(self) -> np.ndarray:
        """Every parameter of the model as the controller believes it."""
        values = self.nominal.copy()
        values[list(self.chosen)] += self.value * self.scale
        return values

    def measure(self, x: np.ndarray) -> None:
        """A measured state at a sample time: update the estimate, start a new prediction."""
        if self.x is not None:
            self.least_squares.update(self.S, x - self.x + self.S @ self.value)
        self.x, self.S = np.asarray(x, float).copy(), np.zeros((len(x), len(self.chosen)))

    def predict(self, control_fn: ca.Function, t0: float, h: float, segment_params,
                v: np.ndarray) -> None:
        """Advance the prediction over one segment with the command v (no limits)."""
        m = self.model.m
        p = np.concatenate([[t0, h], segment_params, v, np.full(m, BIG), self.parameters()])
        end, Jx, Jp = _prediction(self.model, control_fn, self.tol, self.chosen)(
            np.r_[self.x, 0.0], p)
        self.S = np.array(Jx) @ self.S + np.array(Jp) * self.scale
        self.x = np.array(end).ravel()
