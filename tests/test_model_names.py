"""Issue 25, one friction: Pfaffian controls are matched to the actuated coordinates by name,
or a mismatch is refused (0.2 read them by position without a word)."""

import casadi as ca
import numpy as np
import pytest

from workbench import ProblemError
from workbench.models import load_model

UNICYCLE = """name: pf_unicycle
states: [{{name: x, unit: m}}, {{name: y, unit: m}}, {{name: theta, angle: true}}]
controls: {controls}
pfaffian:
  A: [[sin(theta), -cos(theta), 0]]
  actuated: [x, theta]
"""


def _model(tmp_path, controls):
    path = tmp_path / "model.yaml"
    path.write_text(UNICYCLE.format(controls=controls))
    return load_model(path)


def test_controls_named_as_rates_drive_their_coordinates(tmp_path):
    m = _model(tmp_path, "[{name: dtheta, unit: rad/s}, {name: dx, unit: m/s}]")
    G = np.array(ca.Function("G", [m.q], [m.G])([0.0, 0.0, 0.3]))
    assert m.control_names == ("dtheta", "dx")
    np.testing.assert_allclose(G[:, 0], [0, 0, 1])                  # dtheta turns theta
    np.testing.assert_allclose(G[:, 1], [1, np.tan(0.3), 0])        # dx moves x (and y)


def test_a_rate_name_on_the_wrong_coordinate_is_refused(tmp_path):
    with pytest.raises(ProblemError, match=r"controls: 'dtheta' is named as the rate of theta, "
                                           r"but by position it drives x"):
        _model(tmp_path, "[{name: dtheta, unit: rad/s}, {name: v, unit: m/s}]")


def test_other_names_keep_the_order_of_actuated(tmp_path):
    m = _model(tmp_path, "[{name: v, unit: m/s}, {name: w, unit: rad/s}]")
    G = np.array(ca.Function("G", [m.q], [m.G])([0.0, 0.0, 0.3]))
    np.testing.assert_allclose(G[:, 0], [1, np.tan(0.3), 0])
    np.testing.assert_allclose(G[:, 1], [0, 0, 1])
