"""Exception family of nhplan.

Each error is also a builtin, so callers may catch ``ValueError`` or ``RuntimeError``
without importing nhplan.  User errors (bad problem files, bad arguments) are
``InputError``; the command line prints them as one line and exits with code 2.
A planner that does not converge does not raise: it returns a result with
``success = False`` and a status (see ``workbench.planners.base``).
"""


import unicodedata

MESSAGE_LIMIT = 600
"""The longest message nhplan prints about bad input (longer ones are cut in the middle)."""


def one_line(text: str, limit: int = MESSAGE_LIMIT) -> str:
    """``text`` as one printable line: line breaks, control, format (zero-width, bidi) and
    escape characters shown as escapes, and at most ``limit`` characters (the middle cut),
    so that a message never spans lines, never moves the cursor and never echoes a file."""
    out = []
    for ch in str(text):
        if ch in "\n\r\t":
            out.append({"\n": "\\n", "\r": "\\r", "\t": " "}[ch])
        elif unicodedata.category(ch) in ("Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp"):
            out.append(f"\\x{ord(ch):02x}" if ord(ch) < 256 else f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    line = "".join(out)
    if len(line) > limit:
        keep = (limit - 5) // 2
        line = f"{line[:keep]} ... {line[-keep:]}"
    return line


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
