"""The fault sweep (issue 10, item 6): the sweep file, the cells, a tiny real
sweep through the process pool with its journal and resume, the heat map,
and the seeded push direction."""

import json
import math

import numpy as np
import numpy.testing as npt
import pytest

from pydrake.common import RandomGenerator
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_handover import cli
from drake_handover.scenario import (OperatorConfig, PushConfig,
                                     ScenarioError, load_scenario)
from drake_handover.studies.sweep import (format_sweep_table, load_sweep,
                                  parse_sweep, plan_sweep, read_journal,
                                  run_sweep, write_heatmaps)
from drake_handover.systems.operator import add_operator

from conftest import SCENARIOS

ROOT = SCENARIOS.parent

TWO_AXES = """
grids: [{axes: [latency, wrong]}]
axes:
- values:
  - {label: 0 ms, override: "mocap: {latency_s: 0.0}"}
  - {label: 20 ms, override: "mocap: {latency_s: 0.02}"}
  name: latency
- name: wrong
  alone: false
  values:
  - {label: 0 %, override: ""}
  - {label: 5 %, override: "mocap: {outlier_probability: 0.05}"}
  - {label: 10 %, override: "mocap: {outlier_probability: 0.1}"}
"""


@pytest.fixture(scope="module")
def handover():
    return load_scenario(SCENARIOS / "handover.yaml")


def test_the_shipped_sweep_is_the_issues_grid(handover):
    sweep = load_sweep(ROOT / "sweeps" / "faults.yaml")
    sizes = {a.name: len(a.values) for a in sweep.axes}
    assert sizes == {"latency": 4, "wrong_samples": 4, "occlusion": 3,
                     "push": 3, "noise": 3, "box_mass": 3, "friction": 2}
    assert [g.axes for g in sweep.grids] == [["latency", "wrong_samples"]]
    plan = plan_sweep(handover, sweep, 2)
    # 22 values one at a time + the 4 x 4 grid.
    assert len(plan.cells) == 22 + 16
    assert plan.rules == ["posterior_hysteresis", "paper_normal",
                          "threshold_eq2"]
    # Every value that is the scenario's own is one cell of runs.
    nominal = {c.key for c in plan.cells if c.name in (
        "latency=0 ms", "noise=1 mm", "box_mass=1.5 kg", "friction=1.0",
        "latency=0 ms, wrong_samples=0 %")}
    assert len(nominal) == 1
    # The confidence rule in every cell on both seeds; the baselines only
    # in the grid's cells (on at most the first 2 seeds: here both).
    grid_keys = {c.key for c in plan.cells if len(c.labels) == 2}
    assert len(plan.tasks) == (len({c.key for c in plan.cells})
                               + 2 * len(grid_keys)) * 2
    assert all(c.rules == ["posterior_hysteresis"] for c in plan.cells
               if len(c.labels) == 1)
    assert all(len(c.rules) == 3 for c in plan.cells if len(c.labels) == 2)
    push = load_scenario(scenario_text=next(
        c.text for c in plan.cells if c.name == "push=50 N"))
    assert push.operator.pushes[0].direction == "random"
    assert np.linalg.norm(push.operator.pushes[0].force) == 50.0


def test_cells_are_the_axes_alone_then_the_grid_on_the_same_seeds(handover):
    plan = plan_sweep(handover, parse_sweep(TWO_AXES), 3)
    assert [c.name for c in plan.cells] == [
        "latency=0 ms", "latency=20 ms",
        "latency=0 ms, wrong=0 %", "latency=0 ms, wrong=5 %",
        "latency=0 ms, wrong=10 %", "latency=20 ms, wrong=0 %",
        "latency=20 ms, wrong=5 %", "latency=20 ms, wrong=10 %"]
    cells = {c.name: load_scenario(scenario_text=c.text) for c in plan.cells}
    both = cells["latency=20 ms, wrong=10 %"]
    assert both.mocap.latency_s == 0.02
    assert both.mocap.outlier_probability == 0.1
    assert cells["latency=20 ms"].mocap.outlier_probability == 0.0
    assert plan.seeds == [0, 1, 2]
    # The same seeds in every cell, for every rule; equal scenarios
    # (latency 0 alone and with 0 % wrong samples) share their tasks.
    keys = {c.key for c in plan.cells}
    assert len(keys) == 6
    assert set(plan.tasks) == {(k, r, s) for k in keys for r in plan.rules
                               for s in (0, 1, 2)}
    # Seed-major, so a sweep stopped part way covers every cell alike.
    assert [s for _, _, s in plan.tasks] == sorted(
        s for _, _, s in plan.tasks)
    # A grid's own rules on its first seeds; the axes alone keep the
    # sweep's.
    own = plan_sweep(handover, parse_sweep(TWO_AXES.replace(
        "{axes: [latency, wrong]}",
        "{axes: [latency, wrong], rules: [threshold_eq2], seeds: 2}")), 3)
    assert own.rules == plan.rules
    by_name = {c.name: c for c in own.cells}
    assert by_name["latency=20 ms"].rules == plan.rules
    assert by_name["latency=20 ms"].seeds == {r: [0, 1, 2]
                                              for r in plan.rules}
    # (threshold_eq2 is already the sweep's here: on every seed.)
    assert by_name["latency=20 ms, wrong=5 %"].seeds["threshold_eq2"] == [
        0, 1, 2]
    extra = plan_sweep(handover, parse_sweep(
        "rules: [posterior_hysteresis]\n" + TWO_AXES.replace(
            "{axes: [latency, wrong]}",
            "{axes: [latency, wrong], rules: [threshold_eq2], seeds: 2}")), 3)
    cells = {c.name: c for c in extra.cells}
    assert extra.rules == ["posterior_hysteresis", "threshold_eq2"]
    assert cells["latency=20 ms"].seeds == {"posterior_hysteresis": [0, 1, 2]}
    assert cells["latency=20 ms, wrong=5 %"].seeds == {
        "posterior_hysteresis": [0, 1, 2], "threshold_eq2": [0, 1]}
    assert ((cells["latency=20 ms, wrong=5 %"].key, "threshold_eq2", 2)
            not in extra.tasks)
    more = plan_sweep(handover, parse_sweep(TWO_AXES.replace(
        "{axes: [latency, wrong]}", "{axes: [latency, wrong], seeds: 4}")), 3)
    assert all(seeds == [0, 1, 2] for c in more.cells
               for seeds in c.seeds.values())
    with pytest.raises(ScenarioError, match=r"sweep.grids\[0\].rules\[0\]"):
        plan_sweep(handover, parse_sweep(TWO_AXES.replace(
            "{axes: [latency, wrong]}",
            "{axes: [latency, wrong], rules: [nosuch]}")), 3)
    sub = plan_sweep(handover, parse_sweep(
        "rules: [threshold_eq2]\n" + TWO_AXES), 1)
    assert sub.rules == ["threshold_eq2"]
    text, rule_index, seed = next(iter(sub.tasks.values()))
    assert rule_index == 2 and seed == 0


@pytest.mark.parametrize("text, message", [
    ("", "is empty; allowed: a mapping of sweep fields"),
    ("axes: []", "sweep.axes = [] is not allowed; allowed: at least one"),
    ("axes: [{name: a, values: [{label: x, override: ''}]}]\nbogus: 1",
     "sweep.bogus is not a known field; allowed: axes, grids, rules"),
    ("axes: [{name: a, values: [{lable: x}]}]",
     "sweep.axes[0].values[0].lable is not a known field"),
    ("axes: [{name: a, values: []}]", "sweep.axes[0].values = []"),
    ("axes: [{name: a, values: [{override: ''}]}]",
     "sweep.axes[0].values[0].label is empty"),
    ("axes: [{name: a, values: [{label: x}, {label: x}]}]",
     "sweep.axes[0].values has duplicate labels"),
    ("axes: [{name: a, values: [{label: x}]}]\ngrids: [{axes: [a, b]}]",
     "sweep.grids[0].axes[1] = 'b' is not allowed; allowed: 'a'"),
    ("axes: [{name: a, values: [{label: x}]}]\ngrids: [{axes: [a]}]",
     "sweep.grids[0].axes has 1 entries; allowed: exactly 2"),
    ("axes: [{name: a, values: [{label: x, override: 3}]}]",
     "sweep.axes[0].values[0].override must be a string"),
    ("axes: [{name: a, name: b}]", "axes[0].name is given twice"),
])
def test_bad_sweep_text_names_the_field(text, message):
    with pytest.raises(ScenarioError, match=None) as e:
        parse_sweep(text)
    assert message in str(e.value)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("override, message", [
    ("mocap: {latency_s: -1.0}",
     "sweep.axes[0].values[0].override: mocap.latency_s = -1.0 is out of "
     "range"),
    ("mocap: {latncy_s: 0.1}", "mocap.latncy_s is not a known field"),
    ("seed: 5", "allowed: overrides of any field but kind and seed"),
    ("mocap: [", "sweep.axes[0].values[0].override: invalid YAML"),
])
def test_bad_overrides_name_the_sweep_field(handover, override, message):
    sweep = parse_sweep("axes: [{name: a, values: [{label: x, override: "
                        + json.dumps(override) + "}]}]")
    with pytest.raises(ScenarioError) as e:
        plan_sweep(handover, sweep, 1)
    assert message in str(e.value)
    assert "\n" not in str(e.value)


def test_unknown_rule_names_the_field(handover):
    sweep = parse_sweep("rules: [nosuch]\naxes: [{name: a, values: "
                        "[{label: x}]}]")
    with pytest.raises(ScenarioError, match=r"sweep.rules\[0\] = 'nosuch'"):
        plan_sweep(handover, sweep, 1)


def test_cli_bad_sweep_exits_2_with_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("axes: [{name: a, values: [{label: x, override: "
                   "'world: {box_mass: -1.0}'}]}]\n")
    handover = str(SCENARIOS / "handover.yaml")
    for argv, message in [
            ([handover, "--sweep", str(bad)],
             "sweep.axes[0].values[0].override: world.box_mass = -1.0"),
            ([handover, "--sweep", str(tmp_path / "no.yaml")],
             "sweep file"),
            ([handover, "--resume"], "--resume needs --sweep"),
            ([str(SCENARIOS / "paper_1d.yaml"), "--sweep", str(bad)],
             "--sweep is available for kind 'handover'")]:
        code = cli.main(["montecarlo", *argv, "--seeds", "1",
                         "--out", str(tmp_path / "out")])
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(err) == 1 and message in err[0], err


def test_tiny_sweep_through_the_pool_journal_and_resume(tmp_path, capsys):
    # Two cells x one rule x one seed of a 0.5 s hand-over (the person is
    # still on the way): the plumbing, on real diagrams.
    scenario = load_scenario(SCENARIOS / "handover.yaml",
                             scenario_text="duration_s: 0.5")
    sweep = parse_sweep("""
rules: [posterior_hysteresis]
axes:
- name: latency
  values:
  - {label: 0 ms, override: "mocap: {latency_s: 0.0}"}
  - {label: 20 ms, override: "mocap: {latency_s: 0.02}"}
""")
    plan = plan_sweep(scenario, sweep, 1)
    assert len(plan.tasks) == 2
    first = run_sweep(plan, 2, tmp_path, progress=False, figure=False)
    assert first["tasks_run"] == 2 and first["tasks_resumed"] == 0
    journal = read_journal(tmp_path / "montecarlo.runs.jsonl")
    assert set(journal) == set(plan.tasks)
    data = json.loads((tmp_path / "montecarlo.json").read_text())
    assert [c["name"] for c in data["cells"]] == ["latency=0 ms",
                                                  "latency=20 ms"]
    for cell in data["cells"]:
        (run,) = cell["runs"]["posterior_hysteresis"]
        assert run["seed"] == 0 and run["transition_count"] == 0
        assert cell["rows"][0]["runs_without_switch"] == 1
    table = (tmp_path / "table.md").read_text()
    assert "| latency=20 ms | posterior_hysteresis | 1 | 0.00 |" in table
    assert table.strip() in capsys.readouterr().out
    # Resumed: nothing left to run, the same results.
    again = run_sweep(plan, 2, tmp_path, resume=True, progress=False,
                      figure=False)
    assert again["tasks_run"] == 0 and again["tasks_resumed"] == 2
    assert again["cells"] == first["cells"]
    # A journal missing one task (and ending in a line cut off by a kill):
    # only that one runs again, serially here, with the same result.
    lines = (tmp_path / "montecarlo.runs.jsonl").read_text().splitlines()
    kept = [ln for ln in lines if json.loads(ln)["cell"] == plan.cells[0].key]
    (tmp_path / "montecarlo.runs.jsonl").write_text(
        "\n".join(kept) + "\n" + lines[0][:20])
    third = run_sweep(plan, 1, tmp_path, resume=True, progress=False,
                      figure=False)
    assert third["tasks_run"] == 1 and third["tasks_resumed"] == 1
    strip = lambda cells: [{**c, "runs": {r: [{k: v for k, v in m.items()  # noqa: E731
                                               if k != "wall_time_s"
                                               and k != "real_time_factor"}
                                              for m in ms]
                                          for r, ms in c["runs"].items()}}
                           for c in cells]
    assert strip(third["cells"])[1]["runs"] == strip(first["cells"])[1]["runs"]


def _synthetic_result():
    rules = ["posterior_hysteresis", "paper_normal"]
    lat, wrong = ["0 ms", "10 ms"], ["0 %", "5 %", "20 %"]
    cells = []
    for i, a in enumerate(lat):
        for j, b in enumerate(wrong):
            cells.append({"name": f"latency={a}, wrong={b}",
                          "labels": {"latency": a, "wrong": b},
                          "rows": [{"rule": r, "seeds": 20, "success_rate":
                                    1.0 - 0.1 * (i + j) * (k + 1)}
                                   for k, r in enumerate(rules)]})
    cells.append({"name": "latency=0 ms", "labels": {"latency": "0 ms"},
                  "rows": [{"rule": r, "success_rate": 0.0} for r in rules]})
    return {"rules": rules, "seeds": 20, "grids": [["latency", "wrong"]],
            "axes": {"latency": lat, "wrong": wrong}, "cells": cells}


def test_heat_map_is_written_from_results(tmp_path):
    from drake_handover.studies.sweep import grid_success
    result = _synthetic_result()
    rows, cols, rates, seeds = grid_success(result, ["latency", "wrong"])
    assert seeds == {"posterior_hysteresis": 20, "paper_normal": 20}
    assert rows == ["0 ms", "10 ms"] and cols == ["0 %", "5 %", "20 %"]
    # Only the grid's cells (not the axis alone), per rule, [row][column].
    npt.assert_allclose(rates["paper_normal"],
                        [[1.0, 0.8, 0.6], [0.8, 0.6, 0.4]])
    axes, path = write_heatmaps(result, tmp_path)
    assert path == tmp_path / "heatmap.png"
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert path.stat().st_size > 5000
    # The cells of one axis alone: one more figure, one row per cell.
    assert axes == tmp_path / "axes.png" and axes.stat().st_size > 5000
    from drake_handover.studies.sweep import axis_cells
    names, rates = axis_cells(result)
    assert names == ["latency=0 ms"]
    assert rates["paper_normal"] == [[0.0]]


def test_table_has_a_row_per_cell_and_rule():
    cells = [{"name": "noise=2 mm", "rows": [{
        "rule": "r", "seeds": 4, "success_rate": 0.75, "dropped": 1,
        "false_entries": None, "false_exits": 2, "runs_without_switch": 0,
        "median_delay_s": 0.02, "p95_delay_s": 0.05, "median_slip_m": 0.003,
        "median_place_error_m": 0.0041, "failures": {"dropped": 1}}]}]
    table = format_sweep_table(cells).splitlines()
    assert len(table) == 3
    assert table[2] == ("| noise=2 mm | r | 4 | 0.75 | 1 | - | 2 | 0 | 20.0 "
                        "| 50.0 | 3.0 | 4.1 | 1 dropped |")


# ---------------------------------------------------------------------------
# The push direction drawn from the seed.
# ---------------------------------------------------------------------------

def _push_at(seed, pushes):
    """The operator's applied force during its pushes, after letting go."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.001),
                                 builder)
    box = plant.AddRigidBody("box",
                             SpatialInertia.SolidBoxWithMass(1.5, .3, .4, .3))
    plant.Finalize()
    plant.SetDefaultFloatingBaseBodyPose(box, RigidTransform([1.6, 0, 1]))
    op = add_operator(builder, OperatorConfig(pushes=pushes), plant, box)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    diagram.SetRandomContext(context, RandomGenerator(seed))
    Simulator(diagram, context).Initialize()
    op_context = op.GetMyContextFromRoot(context)
    op.let_go(op_context, 0.0)
    forces = []
    for push in pushes:
        context.SetTime(push.time_s + 0.5 * push.duration_s)
        (f,) = op.GetOutputPort("applied_force").Eval(op_context)
        forces.append(f.F_Bq_W.translational())
    return np.array(forces)


def test_random_push_direction_is_drawn_from_the_seed():
    pushes = [PushConfig(time_s=0.0, force=[35.0, 0.0, 0.0], duration_s=0.1,
                         direction="random"),
              PushConfig(time_s=1.0, force=[0.0, 20.0, 0.0], duration_s=0.1),
              PushConfig(time_s=2.0, force=[0.0, 30.0, 40.0], duration_s=0.1,
                         direction="random")]
    a, b = _push_at(3, pushes), _push_at(3, pushes)
    npt.assert_array_equal(a, b)
    # The magnitude is kept, horizontal; a fixed push is as given.
    npt.assert_allclose(np.linalg.norm(a, axis=1), [35.0, 20.0, 50.0])
    npt.assert_allclose(a[[0, 2], 2], 0.0)
    npt.assert_array_equal(a[1], [0.0, 20.0, 0.0])
    # Other seeds, other directions (uniform azimuths: all around).
    azimuths = [math.atan2(*_push_at(s, pushes[:1])[0][1::-1])
                for s in range(8)]
    assert len({round(z, 6) for z in azimuths}) == 8
    assert np.ptp(np.mod(azimuths, 2 * np.pi)) > np.pi


def test_fixed_pushes_keep_the_person_s_path_draws():
    # A random push adds a draw after the path's: the path is unchanged.
    def path_end(pushes):
        builder = DiagramBuilder()
        plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.001),
                                     builder)
        box = plant.AddRigidBody(
            "box", SpatialInertia.SolidBoxWithMass(1.5, .3, .4, .3))
        plant.Finalize()
        op = add_operator(builder, OperatorConfig(pushes=pushes), plant, box)
        diagram = builder.Build()
        context = diagram.CreateDefaultContext()
        diagram.SetRandomContext(context, RandomGenerator(5))
        Simulator(diagram, context).Initialize()
        return op.path(op.GetMyContextFromRoot(context)).p1
    random = [PushConfig(direction="random")]
    npt.assert_array_equal(path_end([]), path_end(random))
