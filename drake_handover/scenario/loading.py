"""Loading a scenario: read the file, a strict YAML pre-pass, then Drake's
`yaml_load_typed` and `Scenario.validate()`.

The pre-pass rejects, each in one line that names the field:
  * a file that is missing, a directory, larger than MAX_BYTES, or not UTF-8;
  * an empty document, nesting deeper than MAX_DEPTH, a key given twice;
  * an unknown key, a wrong type, a null section, a list of the wrong length
    (checked before its entries are).
Plain scalars such as `1e3` (YAML 1.2 floats without a dot) load as floats.
Layer: bottom.
"""

import dataclasses
import re
import typing
from pathlib import Path

import yaml

from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from drake_handover.errors import (
    ScenarioError, check_length, check_max_length, did_you_mean)
from drake_handover.scenario.fields import (
    DEFAULT, Check, check_of, is_optional, struct_fields, type_hints)

#: The largest scenario file or --scenario_text, in bytes: 20 times the
#: largest shipped scenario; PyYAML parses about 100 kB/s, so a larger input
#: would take seconds before any field is checked.
MAX_BYTES = 64 * 1024
_BYTES_WHY = "20 times the largest shipped scenario; YAML parsing is slow"
#: The deepest nesting of YAML collections (the deepest field is 4 levels);
#: PyYAML composes recursively and would exhaust the stack.
MAX_DEPTH = 64

# YAML 1.2 floats that YAML 1.1 (PyYAML) reads as strings: an exponent
# without a dot (1e3, -2E-4) or without a sign (1.0e6, .5e3); YAML 1.1 reads
# only 1.0e+6.  Drake's yaml_load_typed reads all of them as numbers.
_FLOAT_EXPONENT = re.compile(
    r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")


def _dotted(parts: list) -> str:
    text = ""
    for part in parts:
        text += part if part.startswith("[") or not text else "." + part
    return text or "(top level)"


class _Loader(yaml.SafeLoader):
    """SafeLoader with a depth cap, no duplicate keys and YAML 1.2 floats."""

    def __init__(self, stream, where: str):
        super().__init__(stream)
        self.where = where
        self.path: list = []
        self.depth = 0

    def compose_node(self, parent, index):
        key = (str(index.value) if isinstance(index, yaml.ScalarNode)
               else f"[{index}]" if isinstance(index, int) else None)
        if key is not None:
            self.path.append(key)
        self.depth += 1
        try:
            if self.depth > MAX_DEPTH:
                shown = _dotted(self.path[:8]) + (
                    "..." if len(self.path) > 8 else "")
                raise ScenarioError(
                    f"{self.where} nests deeper than {MAX_DEPTH} levels at "
                    f"{shown}; allowed: at most {MAX_DEPTH} levels")
            return super().compose_node(parent, index)
        finally:
            self.depth -= 1
            if key is not None:
                self.path.pop()

    def compose_mapping_node(self, anchor):
        node = super().compose_mapping_node(anchor)
        seen: dict = {}
        for key_node, _ in node.value:
            if not isinstance(key_node, yaml.ScalarNode) or key_node.value == "<<":
                continue
            line = key_node.start_mark.line + 1
            if key_node.value in seen:
                field = _dotted(self.path + [str(key_node.value)])
                raise ScenarioError(
                    f"{field} is given twice in {self.where} (lines "
                    f"{seen[key_node.value]} and {line}); allowed: each key "
                    "once")
            seen[key_node.value] = line
        return node


_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_EXPONENT,
                              list("-+.0123456789"))


def parse_yaml(text: str, where: str):
    """The raw YAML data of `text`, read by the strict loader."""
    try:
        loader = _Loader(text, where)    # (it checks the characters)
        try:
            return loader.get_single_data()
        finally:
            loader.dispose()
    except yaml.YAMLError as e:
        first = str(e).splitlines()[0] if str(e) else "syntax error"
        raise ScenarioError(f"{where}: invalid YAML: {first}") from None


def _mapping(data, path: str, what: str) -> None:
    if data is None:
        raise ScenarioError(
            f"{path} is null; allowed: a mapping of {what} fields (omit "
            f"{path} to keep its defaults)")
    if not isinstance(data, dict):
        raise ScenarioError(f"{path or 'scenario'} must be a mapping of "
                            f"fields; got {type(data).__name__}")


def _unknown(key, path: str, names) -> typing.NoReturn:
    where = f"{path}.{key}" if path else str(key)
    raise ScenarioError(f"{where} is not a known field"
                        f"{_did_you_mean(key, path, names)}; allowed: "
                        + ", ".join(sorted(names)))


def _did_you_mean(key, path: str, names) -> str:
    """The closest field of this section; else, when the key is a field of
    another section ('box_mass' at the top level), where it belongs."""
    from drake_handover.scenario import Scenario
    near = did_you_mean(key, names)
    if near:
        return near
    homes = [f"{section}.{field}" for section, field in _all_fields(Scenario)
             if field == str(key) and section != path]
    return f" (did you mean {homes[0]!r}?)" if homes else ""


def _all_fields(schema, prefix: str = ""):
    """(section path, field name) of every field of the dataclass tree."""
    for name, tp in type_hints(schema).items():
        yield prefix, name
        if dataclasses.is_dataclass(tp):
            yield from _all_fields(tp, f"{prefix}.{name}" if prefix else name)


def check_raw(data, schema, path: str = "", chk: Check = DEFAULT) -> None:
    """Walk raw YAML against the schema, so that an unknown key, a wrong
    type, a null section or a list of the wrong length is reported with its
    full dotted path before yaml_load_typed (whose messages name only the
    leaf) reads anything."""
    join = (lambda key: f"{path}.{key}" if path else str(key))
    if dataclasses.is_dataclass(schema):
        _mapping(data, path, schema.__name__)
        hints = type_hints(schema)
        checks = {f.name: check_of(f) for f in dataclasses.fields(schema)}
        moved = getattr(schema, "MOVED", {})
        for key, value in data.items():
            if key in moved:
                new, allowed = moved[key]
                raise ScenarioError(f"{join(key)} has moved to {new}; "
                                    f"allowed: {new} ({allowed})")
            if key not in hints:
                _unknown(key, path, hints)
            check_raw(value, hints[key], join(key), checks[key])
        return
    if isinstance(schema, type) and struct_fields(schema):
        # A bound C++ struct (MultibodyPlantConfig, SimulatorConfig).
        _mapping(data, path, schema.__name__)
        types = {f.name: f.type for f in schema.__fields__}
        sub = chk.fields or {}
        for key, value in data.items():
            if key not in types:
                _unknown(key, path, types)
            check_raw(value, types[key], join(key), sub.get(key, DEFAULT))
        return
    if is_optional(schema):
        if data is None:
            return
        inner = [a for a in typing.get_args(schema) if a is not type(None)]
        check_raw(data, inner[0], path, chk)
        return
    if typing.get_origin(schema) in (list, typing.List):
        if not isinstance(data, list):
            raise ScenarioError(f"{path} must be a list; got {data!r:.60}")
        if chk.length is not None:
            check_length(path, data, chk.length)
        if chk.max_length is not None:
            check_max_length(path, data, chk.max_length, chk.why)
        item_schema = typing.get_args(schema)[0]
        for i, item in enumerate(data):
            check_raw(item, item_schema, f"{path}[{i}]", chk.element())
        return
    if schema is float:
        if isinstance(data, bool) or not isinstance(data, (int, float)):
            raise ScenarioError(f"{path} must be a number; got {data!r:.60}")
    elif schema is int:
        if isinstance(data, bool) or not isinstance(data, int):
            raise ScenarioError(f"{path} must be an integer; got {data!r:.60}")
    elif schema is bool:
        if not isinstance(data, bool):
            raise ScenarioError(
                f"{path} must be true or false; got {data!r:.60}")
    elif schema is str:
        if not isinstance(data, str):
            raise ScenarioError(f"{path} must be a string; got {data!r:.60}")


def _check_size(size: int, what: str) -> None:
    if size > MAX_BYTES:
        raise ScenarioError(f"{what} has {size} bytes; allowed: at most "
                            f"{MAX_BYTES} ({_BYTES_WHY})")


def read_scenario_file(filename, what: str = "scenario file") -> str:
    """The text of a scenario (or other YAML: `what`) file, or
    ScenarioError saying why not."""
    path = Path(filename)
    name = f"{what} {str(path)!r}"
    if path.is_dir():
        raise ScenarioError(f"{name} is a directory; allowed: a YAML file")
    if not path.exists():
        raise ScenarioError(f"{name} does not exist")
    if not path.is_file():
        raise ScenarioError(f"{name} is not a regular file; allowed: a "
                            "YAML file")
    try:
        _check_size(path.stat().st_size, name)
        data = path.read_bytes()
    except OSError as e:
        raise ScenarioError(f"{name} cannot be read ({e.strerror or e})"
                            ) from None
    _check_size(len(data), name)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError(
            f"{name} is not UTF-8 text (byte 0x{data[e.start]:02x} at offset "
            f"{e.start}); allowed: a UTF-8 YAML file") from None


def _load_one(scenario, text: str, where: str,
              child_name: str | None = None):
    from drake_handover.scenario import Scenario
    _check_size(len(text.encode("utf-8", "surrogatepass")), where)
    raw = parse_yaml(text, where)
    names = [f.name for f in dataclasses.fields(Scenario)]
    if child_name is not None:
        if isinstance(raw, dict) and any(key in names for key in raw):
            raise ScenarioError(
                f"--scenario_name {child_name!r}: {where} holds a single "
                "scenario, not named ones; allowed: omit --scenario_name")
        if not isinstance(raw, dict) or child_name not in raw:
            found = sorted(raw) if isinstance(raw, dict) else []
            raise ScenarioError(
                f"--scenario_name {child_name!r} is not in {where}; "
                f"allowed: {', '.join(map(str, found)) or '(none)'}")
        raw = raw[child_name]
        if raw is None:
            raise ScenarioError(
                f"--scenario_name {child_name!r} is empty in {where}; "
                "allowed: a mapping of scenario fields")
    elif raw is None:
        raise ScenarioError(f"{where} is empty; allowed: a mapping of "
                            "scenario fields (kind, seed, duration_s, ...)")
    check_raw(raw, Scenario, "")
    try:
        if child_name is None:
            return yaml_load_typed(schema=Scenario, data=text,
                                   defaults=scenario)
        return yaml_load_typed(schema=Scenario, data=text,
                               child_name=child_name, defaults=scenario)
    except (RuntimeError, ValueError, TypeError) as e:
        msg = " ".join(str(e).split())
        raise ScenarioError(f"{where}: {msg}") from None


def load_scenario(filename: str | Path | None = None, *,
                  scenario_name: str | None = None,
                  scenario_text: str | None = None,
                  seed: int | None = None):
    """Load and validate a scenario.

    `filename` is a YAML file holding one scenario, or (with
    `scenario_name`) a map of named scenarios, or the name of a packaged
    scenario ("handover": `resources.scenario_names()`), as on the command
    line.  `scenario_text` is YAML
    applied on top (Drake's hardware_sim idiom), and `seed` overrides the
    seed.  Raises ScenarioError (one line, naming the field) on any problem.
    """
    from drake_handover.scenario import Scenario
    from drake_handover.resources import scenario_path
    scenario = Scenario()
    if filename is not None:
        path = scenario_path(filename)
        scenario = _load_one(scenario, read_scenario_file(path),
                             str(filename), scenario_name)
    elif scenario_name is not None:
        raise ScenarioError("--scenario_name needs a scenario file")
    if scenario_text:
        scenario = _load_one(scenario, scenario_text, "--scenario_text")
    if seed is not None:
        scenario.seed = seed
    return scenario.validate()


def apply_scenario_text(scenario, text: str, where: str):
    """A copy of `scenario` with the YAML `text` applied on top (as
    --scenario_text), validated; ScenarioError (one line) otherwise."""
    return _load_one(scenario, text, where).validate()


def scenario_to_yaml(scenario) -> str:
    """The scenario as YAML text (for writing beside a run's results)."""
    return yaml_dump_typed(scenario)
