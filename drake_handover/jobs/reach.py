"""Kind `reach`: the free-space phase of the hand-over.

The person carries the box in; the mocap sees it; the free-space chain
(chains/free_space.py: planner, eqs. 14-16 -> centralised IK -> joint
impedance, eq. 18) moves both arms to `planner.standoff` from the faces,
the planner driving the IK directly: no supervisor, no contact controller.

Metrics: arrival_time_gap_s, max_tracking_error_m, min_arm_arm_distance_m,
max_joint_limit_violation_rad, saturated_steps, and more (ground truth:
ground_truth.ReachProbe, sampled every 0.01 s); writes
reach_distances.png.

Layer: jobs (composes chains and systems; runs with runner.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_handover.chains.robot import add_friction_compensation
from drake_handover.chains.free_space import add_free_space_chain
from drake_handover.chains.station import add_world, make_local_meshcat
from drake_handover.scene.truth import ReachProbe
from drake_handover.plots import plot_reach_distances
from drake_handover.results import RunOptions
from drake_handover.runner import measure, run_simulation
from drake_handover.scenario import Scenario, ScenarioError
from drake_handover.jobs.reach_metrics import compute_metrics  # noqa: F401 (its API)

#: The period at which the truth is sampled, s.
SAMPLE_S = 0.01


@dataclass
class Reach:
    """Handles of the reach diagram."""
    diagram: object
    world: object
    planner: object
    ik: object
    impedance: object
    saturation_log: object


def build_reach(scenario: Scenario, meshcat=None) -> Reach:
    """World + person + mocap + the free-space chain, wired."""
    builder = DiagramBuilder()
    world = add_world(builder, scenario, meshcat=meshcat)
    if world.mocap is None or world.operator is None:
        raise ScenarioError("operator.enabled = false: the reach job needs "
                            "the person carrying the box; allowed: true")
    chain = add_free_space_chain(builder, world, scenario)
    builder.Connect(add_friction_compensation(
        builder, scenario, world.robot_state, chain.actuation,
        world.arms), world.robot_actuation)
    step = scenario.plant.time_step or 0.001
    sat_log = LogVectorOutput(chain.saturated, builder, step)
    sat_log.set_name("saturation_log")
    diagram = builder.Build()
    diagram.set_name("reach")
    return Reach(diagram=diagram, world=world, planner=chain.planner,
                 ik=chain.ik, impedance=chain.impedance,
                 saturation_log=sat_log)


class _Samples:
    """The truth after every chunk: pad errors, arm-arm distance, joint-limit
    violation and the planner's gamma."""

    def __init__(self, reach: Reach, scenario: Scenario):
        self.reach = reach
        self.truth = ReachProbe(reach.world, scenario.planner.standoff)
        self.ts, self.errs, self.dists, self.viol, self.gammas = \
            [], [], [], [], []
        self.box_stop = float("nan")

    def start(self, context):
        operator = self.reach.world.operator
        self.box_stop = float(operator.path(
            operator.GetMyContextFromRoot(context)).arrival_time())

    def __call__(self, t, context):
        plant_ctx = self.reach.world.plant.GetMyContextFromRoot(context)
        planner = self.reach.planner
        self.ts.append(t)
        self.errs.append(self.truth.pad_errors(plant_ctx))
        self.dists.append(self.truth.arm_arm_distance(plant_ctx))
        self.viol.append(self.truth.joint_limit_violation(plant_ctx))
        self.gammas.append(planner.GetOutputPort("gamma").Eval(
            planner.GetMyContextFromRoot(context))[0])


def simulate(scenario: Scenario, meshcat=None, live: bool = False,
             progress: bool = False, html=None):
    """Build and run the reach; returns (metrics, samples, reach)."""
    reach = build_reach(scenario, meshcat)
    samples = _Samples(reach, scenario)
    record = run_simulation(reach.diagram, scenario, meshcat=meshcat,
                            live=live, progress=progress, html=html,
                            on_start=samples.start, on_chunk=samples,
                            chunk_s=SAMPLE_S,
                            label="reach")
    metrics = measure(record, lambda: compute_metrics(reach, samples, record,
                                                      scenario))
    return metrics, samples, reach


def run(scenario: Scenario, options: RunOptions) -> dict:
    """Kind `reach` (module doc); writes reach_distances.png (and the
    Meshcat replay with options.html)."""
    meshcat = options.meshcat
    if meshcat is None and options.html is not None:
        meshcat = make_local_meshcat()
    metrics, samples, _ = simulate(scenario, meshcat=meshcat,
                                   live=options.meshcat is not None,
                                   progress=options.progress,
                                   html=options.html)
    if samples.ts:
        arrival = [metrics.get("arrival_time_left_s"),
                   metrics.get("arrival_time_right_s")]
        png = plot_reach_distances(
            np.array(samples.ts), np.array(samples.errs),
            np.array(samples.dists), np.array(samples.gammas),
            Path(options.out_dir) / "reach_distances.png", standoff_tol=0.01,
            safety=scenario.ik.safety_distance, arrival=arrival,
            box_stop=metrics.get("box_stop_time_s"))
        metrics["plot"] = str(png)
    if options.html is not None:
        metrics["html"] = str(options.html)
    return metrics
