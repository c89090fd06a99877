"""Bad input of every class (issue 12): exit status 2 and one stderr line
that names the field and what is allowed, before anything is simulated."""

import dataclasses
import os
import subprocess
import sys
import typing

import pytest

from drake_handover import cli
from drake_handover.scenario import (
    MAX_BYTES, MAX_DEPTH, Scenario, ScenarioError, load_scenario)
from drake_handover.scenario.fields import check_of, struct_fields

from conftest import SCENARIOS

HANDOVER = str(SCENARIOS / "handover.yaml")
PAPER_1D = str(SCENARIOS / "paper_1d.yaml")


def _main_error(capsys, argv):
    """Run the CLI in-process; return its one stderr line (asserting exit 2)."""
    status = cli.main(argv)
    err = capsys.readouterr().err
    assert status == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert lines[0].startswith("drake-handover: error: ")
    return lines[0]


def _run_text(capsys, tmp_path, text, scenario=HANDOVER):
    out = tmp_path / "out"
    line = _main_error(capsys, ["run", scenario, "--out", str(out), "--quiet",
                                "--scenario_text", text])
    assert not (out / "metrics.json").exists()
    return line


def _run_file(capsys, tmp_path, path, *extra):
    out = tmp_path / "out"
    line = _main_error(capsys, ["run", str(path), "--out", str(out),
                                "--quiet", *extra])
    assert not (out / "metrics.json").exists()
    return line


# --- the file itself ------------------------------------------------------

def test_not_utf8(capsys, tmp_path):
    path = tmp_path / "binary.yaml"
    path.write_bytes(b"kind: handover\n\xff\xfe\x00\x81")
    line = _run_file(capsys, tmp_path, path)
    assert "is not UTF-8 text (byte 0xff at offset 15)" in line
    assert "allowed: a UTF-8 YAML file" in line


def test_unprintable_text(capsys, tmp_path):
    # A command line that is not UTF-8 reaches Python as lone surrogates.
    line = _run_text(capsys, tmp_path, "seed: 1\udcff")
    assert "--scenario_text: invalid YAML: unacceptable character" in line


def test_empty_file(capsys, tmp_path):
    path = tmp_path / "empty.yaml"
    path.write_text("# nothing but a comment\n")
    line = _run_file(capsys, tmp_path, path)
    assert "is empty; allowed: a mapping of scenario fields" in line


def test_scenario_path_is_a_directory(capsys, tmp_path):
    line = _run_file(capsys, tmp_path, tmp_path)
    assert "is a directory; allowed: a YAML file" in line


def test_file_too_large_is_rejected_before_parsing(capsys, tmp_path):
    # 13 MB of box_size: rejected from its size, without reading YAML.
    path = tmp_path / "huge.yaml"
    with open(path, "w") as f:
        f.write("world:\n  box_size: [")
        f.write("0.1, " * 2_600_000)
        f.write("0.1]\n")
    line = _run_file(capsys, tmp_path, path)
    assert f"allowed: at most {MAX_BYTES}" in line and "bytes" in line


def test_long_list_is_rejected_by_its_length(capsys, tmp_path):
    text = "world: {box_size: [" + ", ".join(["0.1"] * 5000) + "]}"
    line = _run_text(capsys, tmp_path, text)
    assert "world.box_size has 5000 entries; allowed: exactly 3" in line
    pushes = ", ".join(["{time_s: 1}"] * 101)
    line = _run_text(capsys, tmp_path, f"operator: {{pushes: [{pushes}]}}")
    assert "operator.pushes has 101 entries; allowed: at most 100" in line


# --- YAML structure -------------------------------------------------------

@pytest.mark.parametrize("section", ["mocap", "world", "plant", "simulator",
                                     "operator"])
def test_null_sections(capsys, tmp_path, section):
    line = _run_text(capsys, tmp_path, f"{section}: null")
    assert f"{section} is null; allowed: a mapping of" in line


@pytest.mark.parametrize("text, field", [
    ("seed: null", "seed must be an integer"),
    ("world: {box_xyz: null}", "world.box_xyz must be a list"),
    ("world: {box_xyz: [null, 0, 1]}", "world.box_xyz[0] must be a number"),
    ("plant: {time_step: null}", "plant.time_step must be a number"),
])
def test_null_values(capsys, tmp_path, text, field):
    assert field in _run_text(capsys, tmp_path, text)


@pytest.mark.parametrize("depth", [MAX_DEPTH + 1, 20_000])
def test_deep_nesting(capsys, tmp_path, depth):
    line = _run_text(capsys, tmp_path, "[" * depth + "]" * depth)
    assert f"nests deeper than {MAX_DEPTH} levels" in line
    assert f"allowed: at most {MAX_DEPTH} levels" in line
    d = min(depth, 10_000)    # within MAX_BYTES
    nested = "{a: " * d + "1" + "}" * d
    line = _run_text(capsys, tmp_path, f"world: {nested}")
    assert "at world.a.a.a" in line


def test_duplicate_keys(capsys, tmp_path):
    path = tmp_path / "dup.yaml"
    path.write_text("kind: handover\nworld:\n  box_mass: 1.5\n"
                    "  box_mass: 3.0\n")
    line = _run_file(capsys, tmp_path, path)
    assert "world.box_mass is given twice" in line
    assert "(lines 3 and 4); allowed: each key once" in line
    line = _run_text(capsys, tmp_path, "{seed: 1, seed: 2}")
    assert "seed is given twice" in line


def test_yaml_12_floats_load_as_numbers():
    s = load_scenario(None, scenario_text="kind: handover\nduration_s: 1e3\n"
                      "world: {box_size: [3E-1, 4e-1, +3e-1]}")
    assert s.duration_s == 1000.0 and isinstance(s.duration_s, float)
    assert s.world.box_size == [0.3, 0.4, 0.3]
    # A dot and an unsigned exponent (YAML 1.1 wants 1.0e+7).
    s = load_scenario(None, scenario_text="kind: handover\nworld: "
                      "{box_hydroelastic_modulus: 1.0e7, box_size: [.3e0, "
                      "4.0E-1, +3.e-1]}")
    assert s.world.box_hydroelastic_modulus == 1.0e7
    assert s.world.box_size == [0.3, 0.4, 0.3]
    # An integer field still takes only integers; a string stays a string.
    with pytest.raises(ScenarioError, match="seed must be an integer"):
        load_scenario(None, scenario_text="seed: 1.0e3")
    with pytest.raises(ScenarioError, match="kind"):
        load_scenario(None, scenario_text="kind: 1.0e3")


# --- numbers --------------------------------------------------------------

def _float_leaves(schema, prefix=""):
    """(dotted path, YAML of its value with X there) for every float of the
    schema; X is replaced by the bad number."""
    if dataclasses.is_dataclass(schema):
        hints = typing.get_type_hints(schema)
        fields = [(f.name, hints[f.name], check_of(f))
                  for f in dataclasses.fields(schema)]
    else:
        fields = [(f.name, f.type, None) for f in schema.__fields__]
    for name, tp, chk in fields:
        path = f"{prefix}.{name}" if prefix else name
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if typing.get_origin(tp) is typing.Union:
            tp, args = args[0], typing.get_args(args[0])
        if tp is float:
            yield path, "X"
        elif typing.get_origin(tp) is list and args[0] is float:
            # The default entries (valid), the last one replaced by X.
            good = getattr(schema(), name) or [0.1] * chk.length
            yield (f"{path}[{len(good) - 1}]",
                   "[" + "".join(f"{v!r}, " for v in good[:-1]) + "X]")
        elif typing.get_origin(tp) is list and args[0] in (int, bool, str):
            continue
        elif typing.get_origin(tp) is list:
            for sub, value in _float_leaves(args[0]):
                yield f"{path}[0].{sub}", value
        elif dataclasses.is_dataclass(tp) or struct_fields(tp):
            for sub, value in _float_leaves(tp):
                yield f"{path}.{sub}", value
        elif tp not in (int, bool, str):
            raise AssertionError(f"{path}: unexpected type {tp}")


def _nest(path, leaf):
    """YAML setting the field at `path` (a.b[0].c[2]) to `leaf`, the YAML of
    its whole value (a list for a vector's entry)."""
    parts = path.split(".")
    text = leaf
    for i in reversed(range(len(parts))):
        name, _, index = parts[i].partition("[")
        if index and i < len(parts) - 1:    # one entry of a list of sections
            text = "[" + text + "]"
        text = "{" + name + ": " + text + "}"
    return text


FLOAT_LEAVES = list(_float_leaves(Scenario))


def test_every_float_field_is_reached():
    paths = [p for p, _ in FLOAT_LEAVES]
    assert len(paths) > 120
    for expect in ("duration_s", "mocap.rate_hz", "world.box_xyz[2]",
                   "operator.pushes[0].force[2]", "plant.time_step",
                   "simulator.accuracy", "planner.intercept_xyz[2]",
                   "example_1d.cases[0].noise_std", "confidence.noise_std"):
        assert expect in paths


@pytest.mark.parametrize("bad", [".inf", "-.inf", ".nan"])
def test_non_finite_numbers_anywhere_are_rejected(bad):
    for path, value in FLOAT_LEAVES:
        text = _nest(path, value.replace("X", bad))
        with pytest.raises(ScenarioError) as info:
            load_scenario(None, scenario_text=text)
        msg = str(info.value)
        assert msg.startswith(path + " = "), (text, msg)
        assert "allowed: a finite number" in msg and "\n" not in msg


@pytest.mark.parametrize("text, field", [
    ("duration_s: .inf", "duration_s = inf"),
    ("world: {box_mass: .inf}", "world.box_mass = inf"),
    ("world: {box_xyz: [.nan, 0, 1]}", "world.box_xyz[0] = nan"),
    ("mocap: {rate_hz: .inf}", "mocap.rate_hz = inf"),
    ("mocap: {latency_s: .inf}", "mocap.latency_s = inf"),
    ("mocap: {noise_std: .inf}", "mocap.noise_std = inf"),
    ("confidence: {delta: .inf}", "confidence.delta = inf"),
    ("operator: {pushes: [{force: [1, .nan, 0]}]}",
     "operator.pushes[0].force[1] = nan"),
    ("ik: {period_s: .inf}", "ik.period_s = inf"),
    ("operator: {approach_duration_s: .inf}",
     "operator.approach_duration_s = inf"),
])
def test_issue_table_numbers(capsys, tmp_path, text, field):
    line = _run_text(capsys, tmp_path, text)
    assert field in line and "allowed: a finite number" in line


@pytest.mark.parametrize("text, field, allowed", [
    ("confidence: {window: 1000000000}", "confidence.window = 1000000000",
     "allowed: at most 10000"),
    ("duration_s: 1e6", "duration_s = 1000000.0", "allowed: at most 3600"),
    ("rule: {moving_average_samples: 100000000}",
     "rule.moving_average_samples", "allowed: at most 10000"),
    ("operator: {hesitation_count: 1000000000}", "operator.hesitation_count",
     "allowed: at most 1000"),
])
def test_sizes_have_documented_upper_bounds(capsys, tmp_path, text, field,
                                            allowed):
    line = _run_text(capsys, tmp_path, text)
    assert field in line and allowed in line and "(" in line


def test_paper_1d_samples_are_bounded(capsys, tmp_path):
    line = _run_text(capsys, tmp_path, "{duration_s: 3000}", PAPER_1D)
    assert "duration_s / example_1d.sample_period_s" in line
    assert "allowed: at most 100000" in line


def test_noise_std_and_estimate_noise_cannot_both_be_set(capsys, tmp_path):
    line = _run_text(capsys, tmp_path,
                     "confidence: {noise_std: 0.001, estimate_noise: true}")
    assert "confidence.noise_std = 0.001 is not allowed" in line
    assert "confidence.estimate_noise: true needs confidence.noise_std: null" \
        in line
    s = load_scenario(None, scenario_text="confidence: {estimate_noise: true}")
    assert s.confidence.estimate_noise and s.confidence.noise_std is None


# --- arguments ------------------------------------------------------------

def test_scenario_name_on_a_single_scenario_file(capsys, tmp_path):
    line = _run_file(capsys, tmp_path, HANDOVER, "--scenario_name", "nosuch")
    assert "--scenario_name 'nosuch'" in line
    assert "holds a single scenario" in line
    assert "allowed: omit --scenario_name" in line
    assert "confidence" not in line    # not the field names


def test_html_is_an_existing_directory(capsys, tmp_path):
    line = _run_file(capsys, tmp_path, HANDOVER, "--html", str(tmp_path))
    assert f"--html {str(tmp_path)!r} is a directory" in line


def test_html_cannot_be_written(capsys, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    line = _run_file(capsys, tmp_path, HANDOVER, "--html",
                     str(blocker / "replay.html"))
    assert "--html" in line and "is not writable" in line
    line = _run_file(capsys, tmp_path, HANDOVER, "--html",
                     str(tmp_path / "no" / "replay.html"))
    assert "does not exist; allowed: a file in an existing folder" in line


@pytest.fixture
def captured_workers(monkeypatch):
    """Replace the Monte Carlo runner: record the workers it is given."""
    seen = []
    monkeypatch.setattr(cli, "_resolve", lambda spec: (
        lambda scenario, seeds, workers, out, **kw: seen.append(workers)))
    return seen


@pytest.mark.parametrize("force", [False, True])
def test_workers_are_capped(capsys, tmp_path, captured_workers, force):
    # 3 seeds of every rule paper_1d.yaml compares are 3 x rules jobs.
    jobs = 3 * len(load_scenario(PAPER_1D).montecarlo_rules)
    argv = ["montecarlo", PAPER_1D, "--seeds", "3", "--workers", "100",
            "--rules", "all", "--out", str(tmp_path / "mc")] + (
                ["--force_workers"] if force else [])
    assert cli.main(argv) == 0
    expect = jobs if force else min(jobs, os.cpu_count() or 1)
    assert captured_workers == [expect]
    assert "--workers 100 capped at" in capsys.readouterr().err


def test_workers_and_seeds_out_of_range(capsys, tmp_path):
    for flag, value, allowed in (("--workers", "0", "allowed: >= 1"),
                                 ("--seeds", "0", "allowed: [1, 1000000]")):
        argv = ["montecarlo", PAPER_1D, "--seeds", "3", "--out",
                str(tmp_path / "mc"), flag, value]
        line = _main_error(capsys, argv)
        assert f"{flag} {value} is out of range" in line and allowed in line


def test_installed_command_prints_one_line(tmp_path):
    # The same path as a user's shell: a subprocess, no traceback.
    proc = subprocess.run(
        [sys.executable, "-m", "drake_handover.cli", "run", HANDOVER,
         "--out", str(tmp_path / "out"), "--scenario_text", "mocap: null"],
        capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0, proc.stderr
    assert "mocap is null" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.parametrize("text, right", [
    ("{world: {box_mas: 2.0}}", "'box_mass'"),
    ("{world: {boxmass: 2.0}}", "'box_mass'"),
    ("{box_mass: 2.0}", "'world.box_mass'"),          # in the wrong section
    ("{mocap: {noise_stdd: 0.001}}", "'noise_std'"),
    ("{confidence: {windw: 20}}", "'window'"),
    ("{rule: {selector: treshold}}", "'threshold'"),  # a choice, not a key
    ("{duraton_s: 1.0}", "'duration_s'"),
])
def test_a_misspelled_key_names_the_right_one(capsys, tmp_path, text, right):
    line = _run_text(capsys, tmp_path, text)
    assert f"(did you mean {right}?)" in line


def test_a_misspelled_scenario_name_names_the_right_one(capsys, tmp_path):
    line = _main_error(capsys, ["run", "handovr", "--out", str(tmp_path)])
    assert "(did you mean 'handover'?)" in line


@pytest.mark.parametrize("text, expect", [
    # A user thinking in grams: refused before simulating, with the reason.
    ("{world: {box_mass: 1500}}", "world.box_mass = 1500.0 is too large; "
     "allowed: at most 28 kg (the two iiwa14-class arms carry 14 kg each"),
    ("{mocap: {noise_std: 0.5}}", "mocap.noise_std = 0.5 is too large; "
     "allowed: at most 0.3 m (the box's smallest side"),
    # Units follow the allowed interval: declared, or from the name.
    ("{world: {box_mass: 0}}", "allowed: (0, inf] kg"),
    ("{confidence: {window: 1}}", "allowed: [2, inf] samples"),
    ("{mocap: {latency_s: -0.1}}", "allowed: [0, inf] s"),
    ("{mocap: {rate_hz: 0}}", "allowed: (0, inf] Hz"),
])
def test_physical_bounds_and_units_in_the_message(capsys, tmp_path, text,
                                                  expect):
    assert expect in _run_text(capsys, tmp_path, text)
