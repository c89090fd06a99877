"""The one error helper of the package: every bad value, in a scenario or in
a block's parameters, is reported as one line naming the field (its dotted
path) and what is allowed.

`ScenarioError` is what the command line turns into exit status 2.  `fail`
raises it; the `check_*` helpers are the common cases.  Layer: bottom (no
Drake, no other module of the package).
"""

from __future__ import annotations

import difflib
import math
import typing


class ScenarioError(ValueError):
    """A value that cannot be run.  The message is one line that names the
    field (dotted path) and says what is allowed."""


def did_you_mean(name, names: typing.Iterable) -> str:
    """' (did you mean 'box_mass'?)' for the closest of `names` to a
    misspelled `name` (difflib's ratio >= 0.6, case ignored), else ''."""
    names = [str(n) for n in names]
    folded = {n.lower(): n for n in names}
    close = difflib.get_close_matches(str(name).lower(), list(folded), n=1,
                                      cutoff=0.6)
    return f" (did you mean {folded[close[0]]!r}?)" if close else ""


def fail(path: str, value, allowed: str) -> typing.NoReturn:
    """Raise ScenarioError: `path = value is not allowed; allowed: ...`."""
    raise ScenarioError(f"{path} = {value!r} is not allowed; allowed: {allowed}")


def check_range(path: str, value: float, lo: float | None = None,
                hi: float | None = None, lo_open: bool = False,
                hi_open: bool = False, unit: str = "") -> None:
    """Raise unless lo (<|<=) value (<|<=) hi; None means unbounded.
    `unit` ("kg", "s") follows the allowed interval in the message."""
    ok = isinstance(value, (int, float)) and not math.isnan(value)
    if ok and lo is not None:
        ok = value > lo if lo_open else value >= lo
    if ok and hi is not None:
        ok = value < hi if hi_open else value <= hi
    if not ok:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        lo_s = "-inf" if lo is None else number_text(lo)
        hi_s = "inf" if hi is None else number_text(hi)
        raise ScenarioError(
            f"{path} = {value!r} is out of range; allowed: "
            f"{left}{lo_s}, {hi_s}{right}{' ' + unit if unit else ''}")


def number_text(value: float) -> str:
    """A bound as messages and doc comments print it: ints exactly, floats
    in %g."""
    return str(value) if isinstance(value, int) else f"{value:g}"


def check_choice(path: str, value: str, choices: typing.Sequence[str]) -> None:
    """Raise unless value is one of choices."""
    if value not in choices:
        raise ScenarioError(
            f"{path} = {value!r} is not allowed"
            f"{did_you_mean(value, choices)}; allowed: "
            + ", ".join(repr(c) for c in choices))


def check_length(path: str, value: typing.Sequence, n: int) -> None:
    """Raise unless value has exactly n entries."""
    if len(value) != n:
        raise ScenarioError(
            f"{path} has {len(value)} entries; allowed: exactly {n}")


def check_max_length(path: str, value: typing.Sequence, n: int,
                     why: str) -> None:
    """Raise unless value has at most n entries; `why` is the bound's reason."""
    if len(value) > n:
        raise ScenarioError(
            f"{path} has {len(value)} entries; allowed: at most {n} ({why})")


def check_finite(path: str, value: float) -> None:
    """Raise if value is inf or nan."""
    if not math.isfinite(value):
        fail(path, value, "a finite number")


def check_at_most(path: str, value: float, cap: float, why: str,
                  unit: str = "") -> None:
    """Raise if value exceeds a cap (a size, or a physical bound); `why` is
    the cap's reason, `unit` follows the cap."""
    if value > cap:
        raise ScenarioError(
            f"{path} = {value!r} is too large; allowed: at most "
            f"{number_text(cap)}{' ' + unit if unit else ''} ({why})")
