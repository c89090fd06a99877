"""The one error helper of the package: every bad value, in a scenario or in
a block's parameters, is reported as one line naming the field (its dotted
path) and what is allowed.

`ScenarioError` is what the command line turns into exit status 2.  `fail`
raises it; the `check_*` helpers are the common cases.  Layer: bottom (no
Drake, no other module of the package).
"""

from __future__ import annotations

import math
import typing


class ScenarioError(ValueError):
    """A value that cannot be run.  The message is one line that names the
    field (dotted path) and says what is allowed."""


def fail(path: str, value, allowed: str) -> typing.NoReturn:
    """Raise ScenarioError: `path = value is not allowed; allowed: ...`."""
    raise ScenarioError(f"{path} = {value!r} is not allowed; allowed: {allowed}")


def check_range(path: str, value: float, lo: float | None = None,
                hi: float | None = None, lo_open: bool = False,
                hi_open: bool = False) -> None:
    """Raise unless lo (<|<=) value (<|<=) hi; None means unbounded."""
    ok = isinstance(value, (int, float)) and not math.isnan(value)
    if ok and lo is not None:
        ok = value > lo if lo_open else value >= lo
    if ok and hi is not None:
        ok = value < hi if hi_open else value <= hi
    if not ok:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        lo_s = "-inf" if lo is None else f"{lo:g}"
        hi_s = "inf" if hi is None else f"{hi:g}"
        raise ScenarioError(
            f"{path} = {value!r} is out of range; allowed: "
            f"{left}{lo_s}, {hi_s}{right}")


def check_choice(path: str, value: str, choices: typing.Sequence[str]) -> None:
    """Raise unless value is one of choices."""
    if value not in choices:
        raise ScenarioError(
            f"{path} = {value!r} is not allowed; allowed: "
            + ", ".join(repr(c) for c in choices))


def check_length(path: str, value: typing.Sequence, n: int) -> None:
    """Raise unless value has exactly n entries."""
    if len(value) != n:
        raise ScenarioError(
            f"{path} has {len(value)} entries; allowed: exactly {n}")
