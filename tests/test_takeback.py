"""The take-back end to end (issue 13), a few seconds of simulation: a
person who lifts the box away is felt and released in time, and one who
takes hold and hesitates is not released."""

import pytest

from drake_handover.jobs import takeback
from drake_handover.scenario import load_scenario

FAST = ("{duration_s: %s, takeback: {reach_start_s: 0.9, "
        "reach_start_jitter_s: 0.0, speed_variation: 0.0, "
        "grip_delay_s: [0.1, 0.1], lift_speed: [0.35, 0.35], "
        "hesitation_probability: %s, hesitation_duration_s: [5.0, 5.0], "
        "hesitation_share: [0.25, 0.25], montecarlo_release_rules: []}}")


@pytest.fixture(scope="module")
def lifted():
    scenario = load_scenario("scenarios/takeback.yaml",
                             scenario_text=FAST % (2.6, 0.0))
    return takeback.simulate(scenario)


def test_the_robots_release_when_the_person_carries_it(lifted):
    m, series, _ = lifted
    assert m["status"] == "completed"
    assert m["success"], m
    assert m["false_releases"] == 0 and not m["dropped"]
    # Neither the presenter's hands nor the taker's are touched.
    assert m["hand_contacts"] == 0 and m["min_hand_clearance_m"] > 0.03
    assert 0.0 <= m["release_delay_s"] <= 0.15
    assert m["person_share_at_release"] >= 0.7
    # The exit comes after both pads truly let go of the box.
    assert m["exit_delay_s"] >= 0.0 and not m["exit_before_open"]
    # The support estimate against the plant's contact results: on the
    # realistic robot (takeback.yaml's) mostly the encoders' noise through
    # the momentum observer, 3.2 N of its 3.7 N median (docs/robot.md).
    assert m["estimator_error_N"]["rms"] < 6.0
    assert m["share_error"]["samples"] > 100


def test_a_hesitating_person_is_not_released():
    scenario = load_scenario("scenarios/takeback.yaml",
                             scenario_text=FAST % (2.2, 1.0))
    m, _, _ = takeback.simulate(scenario)
    assert m["hesitating"] and m["grip_time_s"] is not None
    assert m["release_time_s"] is None and m["false_releases"] == 0


def test_run_writes_the_replay_as_the_hand_over_does(tmp_path):
    from drake_handover.results import RunOptions
    scenario = load_scenario("takeback", scenario_text=FAST % (0.3, 0.0))
    m = takeback.run(scenario, RunOptions(out_dir=tmp_path, progress=False))
    html = tmp_path / "replay.html"
    assert m["replay_html"] == str(html)
    # Meshcat's self-contained page, with the recorded animation.
    text = html.read_text()
    assert "<title>Drake MeshCat</title>" in text and len(text) > 10_000


def _realistic(text):
    """The take-back on the realistic robot (takeback.yaml's default:
    link errors, friction, encoders, delay) with `text` on top."""
    return load_scenario("scenarios/takeback.yaml", scenario_text=text)


def test_the_realistic_robot_releases_a_lifting_person_and_not_a_hesitating_one():
    """The model's gravity error and the encoders' noise are not read as
    the person carrying the box (the bias-aware support observer)."""
    m, _, _ = takeback.simulate(_realistic(FAST % (2.2, 1.0)))
    assert m["hesitating"] and m["grip_time_s"] is not None
    assert m["release_time_s"] is None and m["false_releases"] == 0
    m, _, _ = takeback.simulate(_realistic(FAST % (2.6, 0.0)))
    assert m["success"], m
    assert m["false_releases"] == 0 and not m["dropped"]
    assert m["person_share_at_release"] >= 0.7
