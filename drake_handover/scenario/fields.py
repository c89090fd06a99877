"""Declarative field checks: each scenario field carries what is allowed in
its dataclass metadata, and one walker checks a whole tree.

    window: int = spec(30, ge=2, cap=10_000, why="...")

`spec` builds the `dataclasses.field`; its keywords become a `Check`:
  ge / gt / le / lt   bounds: a number, a sibling field's name, or a tuple of
                      sibling names (their sum), e.g. le="entry_threshold";
  choices             the allowed strings;
  cap, why            a size limit (memory or time) or a physical upper
                      bound, and its reason;
  unit                the unit the messages print after a bound ("kg");
                      by default from the field's name (`unit_of`: *_s ->
                      s, *_m -> m, *_hz -> Hz, ...);
  length              a list's exact length; max_length (with why) its limit;
  unique              for a list of sections: a key that must not repeat;
  allow_inf           inf is allowed (every number is finite by default);
  nonempty            for a string: what is allowed instead of "" (the text);
  fields              for a bound C++ struct (MultibodyPlantConfig,
                      SimulatorConfig): name -> Check of its attributes.
A list's Check applies to each entry, after its length.  A section class may
add `constraints(self, path)` for checks across entries of a list.

`Check.doc()` is the text a field's doc comment must contain (e.g. "in [0,
0.2]", ">= 0", "> safety_distance", "at most 10000"); tests compare it with
the source.  Layer: bottom (no Drake systems).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import typing

from drake_handover.errors import (
    ScenarioError, check_at_most, check_choice, check_finite, check_length,
    check_max_length, check_range, fail, number_text)

#: The metadata key of a field's Check.
CHECK = "drake_handover.check"

Bound = typing.Union[float, str, typing.Tuple[str, ...], None]


@dataclasses.dataclass(frozen=True)
class Check:
    """What one field allows (see the module docstring)."""
    lo: Bound = None
    hi: Bound = None
    lo_open: bool = False
    hi_open: bool = False
    choices: typing.Optional[typing.Tuple[str, ...]] = None
    cap: typing.Optional[float] = None
    length: typing.Optional[int] = None
    max_length: typing.Optional[int] = None
    why: str = ""
    unique: typing.Optional[str] = None
    allow_inf: bool = False
    nonempty: typing.Optional[str] = None
    fields: typing.Optional[typing.Mapping[str, "Check"]] = None
    unit: str = ""

    @staticmethod
    def make(ge: Bound = None, gt: Bound = None, le: Bound = None,
             lt: Bound = None, **kw) -> "Check":
        if ge is not None and gt is not None or le is not None and lt is not None:
            raise TypeError("give one of ge/gt and one of le/lt")
        if (kw.get("cap") is not None or kw.get("max_length") is not None) \
                and not kw.get("why"):
            raise TypeError("a size limit needs its reason (why=...)")
        return Check(lo=gt if gt is not None else ge,
                     hi=lt if lt is not None else le,
                     lo_open=gt is not None, hi_open=lt is not None, **kw)

    def element(self) -> "Check":
        """The Check of each entry of a list field."""
        return dataclasses.replace(self, length=None, max_length=None,
                                   unique=None)

    def doc(self) -> str:
        """The allowed range as a doc comment says it ('' if none)."""
        lo, hi = _bound_text(self.lo), _bound_text(self.hi)
        parts = []
        if lo is not None and hi is not None:
            parts.append(f"in {'(' if self.lo_open else '['}{lo}, "
                         f"{hi}{')' if self.hi_open else ']'}")
        elif lo is not None:
            parts.append(f"{'>' if self.lo_open else '>='} {lo}")
        elif hi is not None:
            parts.append(f"{'<' if self.hi_open else '<='} {hi}")
        if self.cap is not None:
            parts.append(f"at most {number_text(self.cap)}")
        return "; ".join(parts)


def _bound_text(bound: Bound) -> str | None:
    if bound is None:
        return None
    if isinstance(bound, str):
        return bound
    if isinstance(bound, tuple):
        return " + ".join(bound)
    return number_text(bound)


DEFAULT = Check()


def spec(default=dataclasses.MISSING, *, factory=None, **check):
    """A dataclass field with its Check in the metadata.  A list default is
    copied per instance; `factory` is dataclasses' default_factory."""
    meta = {CHECK: Check.make(**check)}
    if factory is not None:
        return dataclasses.field(default_factory=factory, metadata=meta)
    if isinstance(default, list):
        return dataclasses.field(default_factory=lambda: list(default),
                                 metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def check_of(f: dataclasses.Field) -> Check:
    return f.metadata.get(CHECK, DEFAULT)


@functools.lru_cache(maxsize=None)
def type_hints(cls) -> dict:
    return typing.get_type_hints(cls)


def is_optional(tp) -> bool:
    return (typing.get_origin(tp) is typing.Union
            and type(None) in typing.get_args(tp))


def struct_fields(value_or_type) -> tuple:
    """The attribute names of a bound C++ struct (DefAttributesUsingSerialize)."""
    cls = value_or_type if isinstance(value_or_type, type) else type(value_or_type)
    return tuple(f.name for f in getattr(cls, "__fields__", ()))


#: A field name's suffix -> its unit (the project's naming convention).
UNIT_SUFFIXES = (("_mps", "m/s"), ("_hz", "Hz"), ("_deg", "deg"),
                 ("_kg", "kg"), ("_s", "s"), ("_m", "m"), ("_n", "N"))


def unit_of(path: str, chk: Check) -> str:
    """The unit of the field at `path`: its Check's, else its name's
    suffix's (UNIT_SUFFIXES), else ''."""
    if chk.unit:
        return chk.unit
    name = path.rsplit(".", 1)[-1].split("[", 1)[0]
    for suffix, unit in UNIT_SUFFIXES:
        if name.endswith(suffix):
            return unit
    return ""


def _resolve(owner, bound: Bound) -> float | None:
    if bound is None or owner is None:
        return bound if not isinstance(bound, (str, tuple)) else None
    if isinstance(bound, str):
        return getattr(owner, bound)
    if isinstance(bound, tuple):
        return sum(getattr(owner, name) for name in bound)
    return bound


def check_value(path: str, value, chk: Check, owner=None, tp=None) -> None:
    """Check one value (and everything inside it) against chk.  `owner` is
    the section holding it (for sibling bounds), `tp` its declared type."""
    if value is None:
        if tp is None or is_optional(tp):
            return
        fail(path, None, "a value (omit the key to keep the default)")
    if dataclasses.is_dataclass(value):
        check_tree(value, path)
        return
    if isinstance(value, (list, tuple)):
        if chk.length is not None:
            check_length(path, value, chk.length)
        if chk.max_length is not None:
            check_max_length(path, value, chk.max_length, chk.why)
        if chk.unique is not None:
            keys = [getattr(item, chk.unique) for item in value]
            if len(set(keys)) != len(keys):
                raise ScenarioError(
                    f"{path} has duplicate {chk.unique}s: {keys}")
        inner = chk.element()
        args = typing.get_args(_strip_optional(tp)) if tp is not None else ()
        for i, item in enumerate(value):
            check_value(f"{path}[{i}]", item, inner, owner,
                        args[0] if args else None)
        return
    if struct_fields(value):
        sub = chk.fields or {}
        for name in struct_fields(value):
            check_value(f"{path}.{name}", getattr(value, name),
                        sub.get(name, DEFAULT), value)
        return
    if isinstance(value, bool):
        return
    if isinstance(value, (int, float)):
        if not chk.allow_inf or math.isnan(value):
            check_finite(path, value)
        unit = unit_of(path, chk)
        if chk.cap is not None:
            check_at_most(path, value, chk.cap, chk.why, unit)
        lo, hi = _resolve(owner, chk.lo), _resolve(owner, chk.hi)
        if lo is not None or hi is not None:
            check_range(path, value, lo, hi, chk.lo_open, chk.hi_open, unit)
        return
    if isinstance(value, str):
        if chk.choices is not None:
            check_choice(path, value, chk.choices)
        if chk.nonempty is not None and not value.strip():
            raise ScenarioError(f"{path} is empty; allowed: {chk.nonempty}")


def _strip_optional(tp):
    if is_optional(tp):
        inner = [a for a in typing.get_args(tp) if a is not type(None)]
        return inner[0]
    return tp


def check_tree(section, path: str = "") -> None:
    """Check every field of a section (a dataclass), depth first, then its
    `constraints` hook; raise ScenarioError naming the first bad field."""
    hints = type_hints(type(section))
    for f in dataclasses.fields(section):
        where = f"{path}.{f.name}" if path else f.name
        check_value(where, getattr(section, f.name), check_of(f), section,
                    hints[f.name])
    hook = getattr(section, "constraints", None)
    if hook is not None:
        hook(path)
