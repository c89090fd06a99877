"""Scenario loading: typed YAML, overrides, and errors that name the field."""

import pytest

from drake_handover.scenario import (Scenario, ScenarioError, load_scenario,
                                     scenario_to_yaml)


def test_defaults_validate():
    s = load_scenario(None)
    assert isinstance(s, Scenario)
    assert s.plant.time_step == 0.001
    assert s.plant.discrete_contact_approximation == "sap"


def test_file_text_and_seed_overrides(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text("seed: 3\nconfidence: {window: 12}\n")
    s = load_scenario(f, scenario_text="confidence: {delta: 0.05}", seed=9)
    assert (s.seed, s.confidence.window, s.confidence.delta) == (9, 12, 0.05)


def test_scenario_name_picks_one_of_several(tmp_path):
    f = tmp_path / "many.yaml"
    f.write_text("a: {seed: 1}\nb: {seed: 2}\n")
    assert load_scenario(f, scenario_name="b").seed == 2
    with pytest.raises(ScenarioError, match="allowed: a, b"):
        load_scenario(f, scenario_name="c")


def test_round_trip_through_yaml():
    s = load_scenario(None, scenario_text="seed: 5\nmocap: {rate_hz: 120}")
    text = scenario_to_yaml(s)
    again = load_scenario(None, scenario_text=text)
    # (MultibodyPlantConfig, a bound C++ struct, has no ==: compare as YAML.)
    assert scenario_to_yaml(again) == text
    assert again.mocap.rate_hz == 120.0 and again.seed == 5


@pytest.mark.parametrize("text, match", [
    ("bogus: 1", r"^bogus is not a known field; allowed: .*confidence"),
    ("confidence: {windw: 3}", r"^confidence.windw is not a known field"),
    ("confidence: {window: 1}", r"confidence.window = 1 .*allowed: \[2, inf\]"),
    ("rule: {entry_threshold: 1.5}", r"rule.entry_threshold .*\(0, 1\)"),
    ("rule: {exit_threshold: 0.995}", r"rule.exit_threshold .*\[0, 0.99\]"),
    ("confidence: {noise_std: -0.1}", r"confidence.noise_std"),
    ("confidence: {delta: abc}", r"confidence.delta must be a number"),
    ("kind: nope", r"kind = 'nope' is not allowed; allowed: 'paper_1d'"),
    ("plant: {bogus: 1}", r"bogus"),
    ("world: {box_size: [0.1, 0.2]}", r"world.box_size has 2 entries"),
    ("montecarlo_rules: [{name: a, selector: x}]",
     r"montecarlo_rules\[0\].selector"),
    ("{unclosed", r"invalid YAML"),
])
def test_errors_name_the_field_and_the_allowed_values(text, match):
    with pytest.raises(ScenarioError, match=match) as info:
        load_scenario(None, scenario_text=text)
    assert "\n" not in str(info.value)


def test_missing_file():
    with pytest.raises(ScenarioError, match="does not exist"):
        load_scenario("/no/such/scenario.yaml")


def _sections(cls=Scenario, seen=None):
    """Every section class of the scenario tree."""
    import dataclasses
    import typing
    seen = [] if seen is None else seen
    if cls in seen:
        return seen
    seen.append(cls)
    for tp in typing.get_type_hints(cls).values():
        for t in (tp, *typing.get_args(tp), *(
                a for arg in typing.get_args(tp) for a in typing.get_args(arg))):
            if dataclasses.is_dataclass(t):
                _sections(t, seen)
    return seen


def _comments(cls) -> dict:
    """field name -> its doc comment (the comment lines just above it)."""
    import inspect
    import re
    out, block = {}, []
    for line in inspect.getsource(cls).splitlines():
        if re.match(r"^    # ", line):
            block.append(line.strip()[2:])
            continue
        m = re.match(r"^    (\w+): ", line)
        if m:
            out[m.group(1)] = " ".join(" ".join(block).split())
        block = []
    return out


def test_doc_comments_state_what_the_checks_allow():
    import dataclasses
    from drake_handover.scenario.fields import check_of
    sections = _sections()
    assert len(sections) > 15
    for cls in sections:
        comments = _comments(cls)
        for f in dataclasses.fields(cls):
            where = f"{cls.__name__}.{f.name}"
            assert comments.get(f.name), f"{where} has no doc comment"
            chk = check_of(f)
            assert chk.doc() in comments[f.name], (where, chk.doc())
            for choice in chk.choices or ():
                assert choice in comments[f.name], (where, choice)


def test_every_list_field_has_a_size_bound():
    import dataclasses
    import typing
    from drake_handover.scenario.fields import check_of
    for cls in _sections():
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            tp = hints[f.name]
            inner = [a for a in typing.get_args(tp) if a is not type(None)]
            if typing.get_origin(tp) is list or (
                    inner and typing.get_origin(inner[0]) is list):
                chk = check_of(f)
                assert chk.length or (chk.max_length and chk.why), f.name


def test_cross_field_checks_use_the_other_fields_values():
    with pytest.raises(ScenarioError, match=r"hold.carry_start_s = 1.0 is out "
                       r"of range; allowed: \(1.5, inf\]"):
        load_scenario(None, scenario_text="hold: {switch_time_s: 0.8, "
                      "carry_start_s: 1.0}")
    with pytest.raises(ScenarioError,
                       match=r"grasp.max_normal_force .*\(200, inf\]"):
        load_scenario(None, scenario_text="grasp: {min_normal_force: 200}")
    with pytest.raises(ScenarioError, match="montecarlo_rules has duplicate "
                       r"names: \['a', 'a'\]"):
        load_scenario(None, scenario_text="montecarlo_rules: [{name: a}, "
                      "{name: a}]")
    with pytest.raises(ScenarioError, match=r"example_1d.cases\[0\].rule = "
                       r"'x' is not allowed; allowed: 'r'"):
        load_scenario(None, scenario_text="example_1d: {rules: [{name: r}], "
                      "cases: [{name: c, rule: x}]}")
