"""Typed scenario configuration, loaded from YAML.

One `Scenario` dataclass tree describes a whole run: which job it is
(`kind`), the seed, and one section per block of the diagram.  It is loaded
with `pydrake.common.yaml.yaml_load_typed` (as in Drake's
`examples/hardware_sim`) after a strict pre-pass over the YAML (loading.py),
then checked by `Scenario.validate()`, because `__post_init__` runs before
the YAML values land.

Every field has a one-line doc comment, and what it allows is declared once,
in its dataclass field (`spec(...)`, fields.py): one walker checks every
field and raises `ScenarioError` naming the field (dotted path) and what is
allowed.  Every number must be finite.  The sections live in sensing_config.py
(confidence, rules, 1-D example, mocap), robot_config.py (the simulated
arms' truth), world_config.py (scene, person) and control_config.py
(planner, IK, impedance, grasp, hold, hand-over, metrics,
Meshcat).  Layer: bottom.  This package imports no diagram and no system.
"""

import typing
from dataclasses import dataclass

from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig

from drake_handover.errors import (  # noqa: F401  (re-exported)
    ScenarioError, check_at_most, check_choice, check_length, check_range)
from drake_handover.scenario.control_config import (  # noqa: F401
    GAMMAS, GraspConfig, HandoverConfig, HoldConfig, IkConfig,
    ImpedanceConfig, MetricsConfig, PlannerConfig, VisualizationConfig)
from drake_handover.scenario.fields import Check, check_tree, spec
from drake_handover.scenario.robot_config import (  # noqa: F401
    FrictionCompensationConfig, RobotConfig, VelocityEstimateConfig)
from drake_handover.scenario.sensing_config import (  # noqa: F401
    SELECTOR_RULES, ConfidenceConfig, Example1dCase,
    Example1dConfig, MocapConfig, RuleConfig)
from drake_handover.scenario.takeback_config import TakebackConfig  # noqa: F401
from drake_handover.scenario.world_config import (  # noqa: F401
    READY_POSTURE, READY_POSTURE_LEFT, READY_POSTURE_RIGHT, ArmMount,
    OperatorConfig, PushConfig, WorldConfig)

SCENARIO_KINDS = ("paper_1d", "world", "reach", "hold", "handover",
                  "takeback")

#: The 1-D job's samples, duration_s / example_1d.sample_period_s: its Monte
#: Carlo draws (250 seeds x samples x 2) noise values at once, 400 MB here.
MAX_1D_SAMPLES = 100_000


def _default_plant_config() -> MultibodyPlantConfig:
    return MultibodyPlantConfig(time_step=0.001,
                                discrete_contact_approximation="sap",
                                contact_model="hydroelastic_with_fallback")


_PLANT_FIELDS = {
    "time_step": Check.make(ge=0),
    "discrete_contact_approximation": Check(
        choices=("", "tamsi", "sap", "similar", "lagged")),
    "contact_model": Check(
        choices=("point", "hydroelastic", "hydroelastic_with_fallback")),
}


@dataclass
class Scenario:
    """Everything one run needs.  See README.md for the format."""
    # The job: paper_1d, world, reach, hold, handover or takeback.
    kind: str = spec("paper_1d", choices=SCENARIO_KINDS)
    # The seed of every random draw (in [0, 4294967295], 2^32 - 1); `--seed`
    # overrides it.
    seed: int = spec(0, ge=0, le=2**32 - 1)
    # Simulated duration in seconds (> 0; at most 3600).
    duration_s: float = spec(3.0, gt=0, cap=3600, why=(
        "one simulated hour: the arm jobs run near real time and keep their "
        "logs in memory"))
    # The confidence estimator's window, delta and noise model.
    confidence: ConfidenceConfig = spec(factory=ConfidenceConfig)
    # The switching rule used by `run`.
    rule: RuleConfig = spec(factory=RuleConfig)
    # The rules compared by `montecarlo` (empty: just `rule`); unique
    # names, at most 64.
    montecarlo_rules: typing.List[RuleConfig] = spec(
        [], unique="name", max_length=64,
        why="each one is a simulation per seed")
    # The 1-D example (kind: paper_1d).
    example_1d: Example1dConfig = spec(factory=Example1dConfig)
    # The MultibodyPlant: SAP at 1 ms by default (time_step >= 0).
    plant: MultibodyPlantConfig = spec(factory=_default_plant_config,
                                       fields=_PLANT_FIELDS)
    # Drake's SimulatorConfig, applied by the runner with ApplySimulatorConfig
    # (target_realtime_rate applies to live Meshcat runs only).
    simulator: SimulatorConfig = spec(factory=SimulatorConfig)
    # The physical scene.
    world: WorldConfig = spec(factory=WorldConfig)
    # The simulated person.
    operator: OperatorConfig = spec(factory=OperatorConfig)
    # The motion capture.
    mocap: MocapConfig = spec(factory=MocapConfig)
    # The simulated arms' truth against the controllers' model: link
    # parameters, joint friction, encoders, drives (all 0: ideal).
    robot: RobotConfig = spec(factory=RobotConfig)
    # The controllers' model of the joints' friction, compensated on every
    # commanded torque (0: none).
    friction_compensation: FrictionCompensationConfig = spec(
        factory=FrictionCompensationConfig)
    # The virtual-object planner.
    planner: PlannerConfig = spec(factory=PlannerConfig)
    # The free-space joint impedance controller.
    impedance: ImpedanceConfig = spec(factory=ImpedanceConfig)
    # The centralised IK of both arms.
    ik: IkConfig = spec(factory=IkConfig)
    # The contact-phase controller.
    grasp: GraspConfig = spec(factory=GraspConfig)
    # The hold job's timeline (kind: hold).
    hold: HoldConfig = spec(factory=HoldConfig)
    # The hand-over job's phases (kind: handover).
    handover: HandoverConfig = spec(factory=HandoverConfig)
    # The take-back job (kind: takeback).
    takeback: TakebackConfig = spec(factory=TakebackConfig)
    # The ground truth's limits behind the metrics (reach, hold, hand-over).
    metrics: MetricsConfig = spec(factory=MetricsConfig)
    # Meshcat.
    visualization: VisualizationConfig = spec(factory=VisualizationConfig)

    def constraints(self, path: str) -> None:
        # A mocap whose noise is larger than the box cannot tell its faces
        # (the grab points) apart: nothing would be learned from it.
        smallest = min(self.world.box_size)
        check_at_most("mocap.noise_std", self.mocap.noise_std, smallest,
                      "the box's smallest side, world.box_size: a noise "
                      "larger than the box hides its faces; millimetres "
                      "given as metres?", "m")
        if self.kind == "paper_1d":
            samples = self.duration_s / self.example_1d.sample_period_s
            check_at_most("duration_s / example_1d.sample_period_s", samples,
                          MAX_1D_SAMPLES,
                          "the 1-D Monte Carlo draws 250 seeds x samples x 2 "
                          "noise values at once")

    def validate(self) -> "Scenario":
        """Check every field; raise ScenarioError naming the first bad one."""
        check_tree(self)
        return self


# The loader needs Scenario, so it is imported after it.
from drake_handover.scenario.loading import (  # noqa: E402,F401
    MAX_BYTES, MAX_DEPTH, load_scenario, scenario_to_yaml)
