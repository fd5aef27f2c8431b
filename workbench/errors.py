"""Exception family of nhplan.

Each error is also a builtin, so callers may catch ``ValueError`` or ``RuntimeError``
without importing nhplan.  User errors (bad problem files, bad arguments) are
``InputError``; the command line prints them as one line and exits with code 2.
A planner that does not converge does not raise: it returns a result with
``success = False`` and a status (see ``workbench.planners.base``).
"""


class NhplanError(Exception):
    """Base class of every error nhplan raises on purpose."""


class InputError(NhplanError, ValueError):
    """Something the user wrote is invalid; the message names the key and the fix."""


class ProblemError(InputError):
    """A problem file or problem dictionary failed validation."""


class ExpressionError(InputError):
    """A formula such as ``pi/8`` could not be parsed."""


class ModelError(InputError):
    """A model name or model parameter is unknown or invalid."""
