"""Small helpers for writing C: identifiers and literals that always compile."""

from __future__ import annotations

import re

import numpy as np

from cpgjax.errors import ExportError

_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
MAX_IDENT = 32


def check_identifier(name: object, what: str) -> str:
    """``name`` if it is a C identifier of at most 32 characters, else ExportError."""
    if not isinstance(name, str) or not _IDENT.match(name):
        raise ExportError(f"{what} {name!r} is not a valid C identifier (letters, digits, '_', not starting with a digit)")
    if len(name) > MAX_IDENT:
        raise ExportError(f"{what} '{name}' is longer than {MAX_IDENT} characters")
    return name


def check_unique(names: list[str], what: str) -> None:
    """Names become upper-case enum constants, so 'Walk' and 'walk' would collide."""
    seen: dict[str, str] = {}
    for name in names:
        key = name.upper()
        if key in seen:
            raise ExportError(f"{what} '{name}' and '{seen[key]}' give the same C name CPG_..._{key}")
        seen[key] = name


def float32(x: float) -> str:
    """A float literal holding float32(x) exactly: shortest round trip, always with a
    '.' or an exponent (printf's %g would give '30' and the 'f' suffix then breaks)."""
    v = np.float32(x)
    if not np.isfinite(v):
        raise ExportError(f"value {x!r} is not finite in float32")
    text = str(v)
    if "." not in text and "e" not in text:
        text += ".0"
    return text + "f"


def int_literal(v: int, bits: int, signed: bool) -> str:
    """An integer literal that is valid for the type on a 16-bit-int compiler."""
    v = int(v)
    lo, hi = (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)
    if not lo <= v <= hi:
        raise ExportError(f"internal: {v} does not fit {'' if signed else 'u'}int{bits}")
    if bits <= 16:
        return str(v)
    if signed and v == lo:
        # -2147483648L is unary minus applied to a literal that does not fit long.
        return f"(-{hi}L - 1)"
    return f"{v}{'L' if signed else 'UL'}"


def array(values, fmt, per_line: int = 8, indent: str = "        ") -> str:
    """``{ a, b, ... }`` with ``fmt`` applied to each value of a 1-D sequence."""
    items = [fmt(v) for v in np.asarray(values).ravel().tolist()]
    if len(items) <= per_line:
        return "{ " + ", ".join(items) + " }"
    lines = [", ".join(items[k : k + per_line]) for k in range(0, len(items), per_line)]
    return "{\n" + ",\n".join(indent + line for line in lines) + "\n" + indent[:-4] + "}"


def matrix(values, fmt, indent: str = "        ") -> str:
    rows = [array(row, fmt, per_line=10**6) for row in np.asarray(values)]
    return "{\n" + ",\n".join(indent + r for r in rows) + "\n" + indent[:-4] + "}"


def comment(text: str) -> str:
    """Text safe inside /* */ (a file name could hold '*/')."""
    return text.replace("*/", "*_/").replace("/*", "/_*")


def c_string(text: str) -> str:
    if not all(32 <= ord(ch) < 127 for ch in text):
        raise ExportError(f"name {text!r} must be printable ASCII")
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'

