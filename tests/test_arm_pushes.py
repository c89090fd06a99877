"""world.arm_pushes (issue 24): the person bumping an arm's link."""

import numpy as np
import pytest
import yaml

from pydrake.systems.analysis import Simulator

from drake_handover import cli
from drake_handover.jobs.world import build_world_job
from drake_handover.scenario import ArmPushConfig, load_scenario
from drake_handover.systems.arm_pushes import ArmPushes, active_pushes

from conftest import SCENARIOS


def _world(pushes, **top):
    data = {"kind": "world", "world": {"arm_pushes": pushes},
            "operator": {"enabled": False}, **top}
    return load_scenario(scenario_text=yaml.safe_dump(data))


def test_active_window_is_half_open():
    pushes = [ArmPushConfig(time_s=0.1, duration_s=0.2),
              ArmPushConfig(time_s=0.25, duration_s=0.1)]
    assert active_pushes(pushes, 0.0999) == []
    assert active_pushes(pushes, 0.1) == [0]
    assert active_pushes(pushes, 0.26) == [0, 1]
    assert active_pushes(pushes, 0.31) == [1]
    assert active_pushes(pushes, 0.35) == []


def test_output_names_the_link_and_the_force():
    scenario = _world([{"time_s": 0.1, "force": [0, 30, 0],
                        "duration_s": 0.2, "arm": "right",
                        "link": "iiwa_link_5"}])
    diagram, world = build_world_job(scenario)
    pusher = diagram.GetSubsystemByName("arm_pushes")
    assert isinstance(pusher, ArmPushes)
    context = pusher.CreateDefaultContext()
    context.SetTime(0.05)
    assert pusher.get_output_port().Eval(context) == []
    context.SetTime(0.2)
    (force,) = pusher.get_output_port().Eval(context)
    body = world.plant.get_body(force.body_index)
    assert body.name() == "iiwa_link_5"
    assert body.model_instance() == world.right_arm
    np.testing.assert_allclose(force.F_Bq_W.translational(), [0, 30, 0])
    np.testing.assert_allclose(force.p_BoBq_B, 0.0)


def test_push_moves_the_pushed_arm_only():
    # 60 N along +x on the left elbow of the held arms for 0.2 s.
    push = {"time_s": 0.05, "force": [60.0, 0.0, 0.0], "duration_s": 0.2,
            "arm": "left", "link": "iiwa_link_4"}
    moved = {}
    for label, pushes in (("pushed", [push]), ("quiet", [])):
        diagram, world = build_world_job(_world(pushes))
        simulator = Simulator(diagram)
        simulator.AdvanceTo(0.2)
        plant_context = world.plant.GetMyContextFromRoot(
            simulator.get_context())
        moved[label] = {
            arm: world.plant.EvalBodyPoseInWorld(
                plant_context, world.plant.GetBodyByName(
                    "iiwa_link_4", instance)).translation().copy()
            for arm, instance in (("left", world.left_arm),
                                  ("right", world.right_arm))}
    dx_left = moved["pushed"]["left"][0] - moved["quiet"]["left"][0]
    dx_right = moved["pushed"]["right"][0] - moved["quiet"]["right"][0]
    assert dx_left > 1e-3          # pushed along the force
    assert abs(dx_right) < 1e-6    # the other arm feels nothing


@pytest.mark.parametrize("entry, needle", [
    ("{arm: middle}", "world.arm_pushes[0].arm = 'middle' is not allowed"),
    ("{link: iiwa_link_9}",
     "world.arm_pushes[0].link = 'iiwa_link_9' is not allowed"),
    ("{duration_s: 0}", "world.arm_pushes[0].duration_s"),
    ("{time_s: -1}", "world.arm_pushes[0].time_s"),
    ("{force: [1, 2]}", "world.arm_pushes[0].force"),
])
def test_bad_arm_push_exits_2_with_one_line(capsys, tmp_path, entry, needle):
    status = cli.main(["run", str(SCENARIOS / "handover.yaml"), "--out",
                       str(tmp_path / "out"), "--quiet", "--scenario_text",
                       f"world: {{arm_pushes: [{entry}]}}"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1, err
    assert needle in err[0], err[0]
    assert not (tmp_path / "out" / "metrics.json").exists()
