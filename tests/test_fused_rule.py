"""The fused rule end to end (issue 24): at 3 mm marker noise, with a
bump on one arm before the touch, the hand-over switches once, soon after
both pads truly touch, and succeeds.  (A bump still acting at the touch
delays the switch instead: seed 2 with this bump over 3.0-4.5 s switched
106 ms after the touch, docs/results_fusion.md.)"""

import drake_handover as dh

from conftest import IDEAL, SCENARIOS

FUSED = """
rule: {name: fused, selector: confidence, evidence: fused,
       entry_threshold: 0.99, exit_threshold: 0.01}
mocap: {noise_std: 0.003}
world: {arm_pushes: [{time_s: 2.0, force: [0.0, -40.0, 0.0],
                      duration_s: 1.0, arm: left, link: iiwa_link_4}]}
"""


def test_fused_rule_switches_once_soon_after_the_touch_despite_noise_and_a_bump():
    # On the ideal robot: the fused rule's force model (rule.force_noise_n,
    # contact_force_n) is calibrated there; on the realistic robot the
    # observer's force is ~10x noisier (docs/results_fusion.md) and its
    # calibration is the fusion's open work.
    scenario = dh.load_scenario(str(SCENARIOS / "handover.yaml"),
                                scenario_text=IDEAL + FUSED, seed=0)
    station = dh.build(scenario)
    metrics = dh.simulate(station, dh.make_simulator(station))
    assert metrics["false_entries"] == 0
    assert metrics["false_exits"] == 0
    assert metrics["success"], metrics.get("failure_reason")
    # The mocap-only criterion needs ~0.5 s at 3 mm (docs/faults_table.md).
    assert metrics["detection_delay_s"] < 0.05
    # A switch before the first touch is one within delta of it: every
    # pad's true gap then is below the criterion's contact distance.
    if metrics["detection_delay_s"] < 0.0:
        assert max(metrics["gap_at_switch_m"]) <= scenario.confidence.delta
