"""Exception family of nhplan.

Each error is also a builtin, so callers may catch ``ValueError`` or ``RuntimeError``
without importing nhplan.  User errors (bad problem files, bad arguments) are
``InputError``; the command line prints them as one line and exits with code 2.
A planner that does not converge does not raise: it returns a result with
``success = False`` and a status (see ``workbench.planners.base``).
"""


import re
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


_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,63}")


def key_name(key: object) -> str | None:
    """A key of a user's file as it may be shown in a message: ASCII identifiers of up to 64
    characters (``lji``, ``max_iter``), else None (say "a key"), so that an error about a
    file never prints what is in it (a secret, a password hash, a line of another file)."""
    return key if isinstance(key, str) and _IDENTIFIER.fullmatch(key) else None


def shown_key(key: object) -> str:
    """``'max_iter'`` for an identifier key, "a key" for anything else (see :func:`key_name`)."""
    name = key_name(key)
    return repr(name) if name is not None else "a key"


_FORMULA = re.compile(r"[A-Za-z0-9_ .+\-*/^(),]{0,80}")
_NUMERIC = re.compile(r"[0-9 .+\-*/^(),eE]*")
_MATH = {"pi", "e", "inf", "nan", "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh",
         "cosh", "tanh", "exp", "log", "sqrt"}
SHOWN_TEXT = 12
"""The longest text of a file a message repeats (a planner's name, a typo of an option);
longer texts are described, not shown: they may be a line of a file that is no input."""


def shown_value(value: object) -> str:
    """A value of a user's file as a message may show it: numbers, booleans and short texts
    made of the characters of names and formulas (``'lij'``, ``'pi/0'``) as written; any
    other text as "a text of N characters", any other value by its type, so that an error
    never echoes a line of a file that was not meant to be read (a key, a hash)."""
    if value is None or isinstance(value, (bool, int, float)):
        text = repr(value)
        return text if len(text) <= 40 else f"a number of {len(text)} digits"
    if isinstance(value, str):
        words = set(re.findall(r"[A-Za-z_][A-Za-z_0-9]*", value))
        arithmetic = _NUMERIC.fullmatch(re.sub(r"[A-Za-z_][A-Za-z_0-9]*", "1", value)) and \
            words <= _MATH
        if _FORMULA.fullmatch(value) and (len(value) <= SHOWN_TEXT or arithmetic):
            return repr(value)
        return f"a text of {len(value)} characters"
    return {dict: "a mapping", list: "a list"}.get(type(value), f"a {type(value).__name__}")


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
