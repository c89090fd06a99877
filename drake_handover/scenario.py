"""Typed scenario configuration, loaded from YAML.

One `Scenario` dataclass tree describes a whole run: which job it is
(`kind`), the seed, and one section per block of the diagram.  It is loaded
with `pydrake.common.yaml.yaml_load_typed` (as in Drake's
`examples/hardware_sim`), then checked by `Scenario.validate()`, because
`__post_init__` runs before the YAML values land.

Every field has a one-line doc comment.  Each section owns a `validate(path)`
method that raises `ScenarioError` naming the field (dotted path) and the
allowed range.  Layer: bottom.  This module imports no diagram and no system.
"""



import dataclasses
import math
import typing
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from pydrake.common.yaml import yaml_load_typed
from pydrake.multibody.plant import MultibodyPlantConfig


class ScenarioError(ValueError):
    """A scenario that cannot be run.  The message is one line that names the
    field (dotted path) and says what is allowed."""


# ---------------------------------------------------------------------------
# Field checks: each raises ScenarioError naming `path` and the allowed range.
# ---------------------------------------------------------------------------

def check_range(path: str, value: float, lo: float | None = None,
                hi: float | None = None, lo_open: bool = False,
                hi_open: bool = False) -> None:
    """Raise unless lo (<|<=) value (<|<=) hi; None means unbounded."""
    ok = isinstance(value, (int, float)) and not math.isnan(value)
    if ok and lo is not None:
        ok = value > lo if lo_open else value >= lo
    if ok and hi is not None:
        ok = value < hi if hi_open else value <= hi
    if not ok:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        lo_s = "-inf" if lo is None else f"{lo:g}"
        hi_s = "inf" if hi is None else f"{hi:g}"
        raise ScenarioError(
            f"{path} = {value!r} is out of range; allowed: "
            f"{left}{lo_s}, {hi_s}{right}")


def check_choice(path: str, value: str, choices: typing.Sequence[str]) -> None:
    """Raise unless value is one of choices."""
    if value not in choices:
        raise ScenarioError(
            f"{path} = {value!r} is not allowed; allowed: "
            + ", ".join(repr(c) for c in choices))


def check_length(path: str, value: typing.Sequence, n: int) -> None:
    """Raise unless value has exactly n entries."""
    if len(value) != n:
        raise ScenarioError(
            f"{path} has {len(value)} entries; allowed: exactly {n}")


# ---------------------------------------------------------------------------
# The confidence criterion and the selector rules (eqs. 2, 5-9).
# ---------------------------------------------------------------------------

PROBABILITY_MODELS = ("paper_normal", "paper_chi", "posterior")
SELECTOR_RULES = ("confidence", "threshold", "debounce", "moving_average")


@dataclass
class ConfidenceConfig:
    """The windowed confidence estimator of eq. (8) (NOTES.md)."""
    # T_k: the number of valid samples in the window (>= 2).
    window: int = 30
    # delta: the contact distance threshold of eqs. (2) and (8), in metres (> 0).
    delta: float = 0.02
    # sigma~ per axis of the relative vector (>= 0); None derives it from the
    # sensors' noise, sqrt(sigma_system^2 + sigma_agent^2).
    noise_std: typing.Optional[float] = None
    # Estimate sigma~ from the window's sample covariance instead (needs window > d).
    estimate_noise: bool = False
    # Outlier gate k: reject a sample farther than k*sigma~ from the window
    # median (0 disables; else > 0).
    outlier_gate: float = 0.0

    def validate(self, path: str) -> None:
        check_range(f"{path}.window", self.window, 2)
        check_range(f"{path}.delta", self.delta, 0.0, lo_open=True)
        if self.noise_std is not None:
            check_range(f"{path}.noise_std", self.noise_std, 0.0)
        check_range(f"{path}.outlier_gate", self.outlier_gate, 0.0)


@dataclass
class RuleConfig:
    """One switching rule: the paper's criterion (eq. 9) or a baseline."""
    # A short name for tables and plots.
    name: str = "posterior_hysteresis"
    # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
    selector: str = "confidence"
    # For selector=confidence: paper_normal, paper_chi or posterior.
    model: str = "posterior"
    # delta_p: enter contact when P > entry_threshold; in (0, 1).
    entry_threshold: float = 0.99
    # delta_p_exit: leave contact when P < exit_threshold; in [0, entry_threshold].
    # Equal to entry_threshold is the paper's rule exactly.
    exit_threshold: float = 0.5
    # Minimum time in a mode before the next switch, in seconds (>= 0).
    min_dwell_s: float = 0.0
    # For selector=debounce: consecutive samples within delta needed (>= 1).
    debounce_samples: int = 10
    # For selector=moving_average: samples averaged (>= 1).
    moving_average_samples: int = 30

    def validate(self, path: str) -> None:
        check_choice(f"{path}.selector", self.selector, SELECTOR_RULES)
        check_choice(f"{path}.model", self.model, PROBABILITY_MODELS)
        check_range(f"{path}.entry_threshold", self.entry_threshold, 0.0, 1.0,
                    lo_open=True, hi_open=True)
        check_range(f"{path}.exit_threshold", self.exit_threshold, 0.0,
                    self.entry_threshold)
        check_range(f"{path}.min_dwell_s", self.min_dwell_s, 0.0)
        check_range(f"{path}.debounce_samples", self.debounce_samples, 1)
        check_range(f"{path}.moving_average_samples",
                    self.moving_average_samples, 1)


# ---------------------------------------------------------------------------
# The paper's 1-D example (eqs. 10-11, Fig. 2).
# ---------------------------------------------------------------------------

@dataclass
class Example1dCase:
    """One case of the 1-D example: a rule and a noise level."""
    # A short name for the case (used in metrics and figure panels).
    name: str = "noisy_confidence"
    # The name of a rule in Example1dConfig.rules.
    rule: str = "posterior_hysteresis"
    # Measurement noise std on both x and x^e (>= 0).
    noise_std: float = 0.007


@dataclass
class Example1dConfig:
    """The 1-D system of eq. (10) and agent of eq. (11)."""
    # x(0) of eq. (10).
    x0: float = 0.1
    # x^e(0) of eq. (11).
    xe0: float = 0.0
    # Agent velocity of eq. (11), x^e' (per second).
    agent_velocity: float = 0.1
    # Sensor sampling period in seconds (> 0).
    sample_period_s: float = 0.001
    # Measurement noise std on x and x^e, for Monte Carlo (>= 0).
    noise_std: float = 0.007
    # The rules available to cases and Monte Carlo.
    rules: typing.List[RuleConfig] = field(default_factory=list)
    # The cases `run` simulates (Fig. 2 has four).
    cases: typing.List[Example1dCase] = field(default_factory=list)

    def validate(self, path: str) -> None:
        check_range(f"{path}.sample_period_s", self.sample_period_s, 0.0,
                    lo_open=True)
        check_range(f"{path}.noise_std", self.noise_std, 0.0)
        names = [r.name for r in self.rules]
        for i, rule in enumerate(self.rules):
            rule.validate(f"{path}.rules[{i}]")
        if len(set(names)) != len(names):
            raise ScenarioError(f"{path}.rules has duplicate names: {names}")
        for i, case in enumerate(self.cases):
            check_choice(f"{path}.cases[{i}].rule", case.rule, names)
            check_range(f"{path}.cases[{i}].noise_std", case.noise_std, 0.0)


# ---------------------------------------------------------------------------
# The dual-arm world (issue: the world).  Sections owned by the world blocks.
# ---------------------------------------------------------------------------

@dataclass
class ArmMount:
    """Where one arm's base is welded, in the world frame."""
    # Base position [x, y, z] in metres.
    xyz: typing.List[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    # Base orientation [roll, pitch, yaw] in degrees.
    rpy_deg: typing.List[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    # Initial joint positions q1..q7 in radians.
    q0: typing.List[float] = field(default_factory=lambda: [0.0] * 7)

    def validate(self, path: str) -> None:
        check_length(f"{path}.xyz", self.xyz, 3)
        check_length(f"{path}.rpy_deg", self.rpy_deg, 3)
        check_length(f"{path}.q0", self.q0, 7)


@dataclass
class WorldConfig:
    """The physical scene: arms, box, table."""
    # The arm model, a package:// URL or a path relative to models/.
    arm_model: str = "package://drake_handover/iiwa14/iiwa14.urdf"
    # The scene's model directives (arms' welds and the table).
    directives: str = "package://drake_handover/handover_scene.dmd.yaml"
    # The left arm's mount (the arm on +y).
    left_arm: ArmMount = field(default_factory=ArmMount)
    # The right arm's mount (the arm on -y).
    right_arm: ArmMount = field(default_factory=ArmMount)
    # Box size [x, y, z] in metres (each in (0, 1]).
    box_size: typing.List[float] = field(default_factory=lambda: [0.3, 0.4, 0.3])
    # Box mass in kg (> 0).
    box_mass: float = 1.5
    # Coulomb friction between the pads and the box (> 0).
    pad_friction: float = 1.0
    # Coulomb friction of everything else (> 0).
    friction: float = 0.5
    # Initial box position [x, y, z] in metres.
    box_xyz: typing.List[float] = field(default_factory=lambda: [1.6, 0.0, 1.0])
    # Place target on the table [x, y] in metres.
    place_target_xy: typing.List[float] = field(default_factory=lambda: [0.6, 0.0])

    def validate(self, path: str) -> None:
        self.left_arm.validate(f"{path}.left_arm")
        self.right_arm.validate(f"{path}.right_arm")
        check_length(f"{path}.box_size", self.box_size, 3)
        for i, s in enumerate(self.box_size):
            check_range(f"{path}.box_size[{i}]", s, 0.0, 1.0, lo_open=True)
        check_range(f"{path}.box_mass", self.box_mass, 0.0, lo_open=True)
        check_range(f"{path}.pad_friction", self.pad_friction, 0.0, lo_open=True)
        check_range(f"{path}.friction", self.friction, 0.0, lo_open=True)
        check_length(f"{path}.box_xyz", self.box_xyz, 3)
        check_length(f"{path}.place_target_xy", self.place_target_xy, 2)


@dataclass
class OperatorConfig:
    """The simulated person who carries the box (operator.py)."""
    # Whether the person carries the box at all.
    enabled: bool = True

    def validate(self, path: str) -> None:
        pass


@dataclass
class MocapConfig:
    """The motion-capture sensor (mocap.py)."""
    # Sampling rate in Hz (> 0); 240 in the paper.
    rate_hz: float = 240.0
    # Gaussian noise std per axis on each marker, metres (>= 0).
    noise_std: float = 0.001
    # Marker offset inside the box from each grab face, metres (>= 0); 0.17 in the paper.
    marker_offset: float = 0.17

    def validate(self, path: str) -> None:
        check_range(f"{path}.rate_hz", self.rate_hz, 0.0, lo_open=True)
        check_range(f"{path}.noise_std", self.noise_std, 0.0)
        check_range(f"{path}.marker_offset", self.marker_offset, 0.0)


@dataclass
class PlannerConfig:
    """The virtual-object planner of eqs. (14)-(16) (virtual_object.py)."""
    # Standoff of each pad from its face before contact, metres (>= 0).
    standoff: float = 0.005

    def validate(self, path: str) -> None:
        check_range(f"{path}.standoff", self.standoff, 0.0)


@dataclass
class ImpedanceConfig:
    """The joint impedance controller of eq. (18) (impedance.py)."""
    # K_d diagonal, one per joint (7 entries, shared by both arms; > 0).
    stiffness: typing.List[float] = field(
        default_factory=lambda: [400.0] * 7)
    # D_d diagonal, one per joint (7 entries; > 0).
    damping: typing.List[float] = field(default_factory=lambda: [40.0] * 7)

    def validate(self, path: str) -> None:
        check_length(f"{path}.stiffness", self.stiffness, 7)
        check_length(f"{path}.damping", self.damping, 7)
        for i, k in enumerate(self.stiffness):
            check_range(f"{path}.stiffness[{i}]", k, 0.0, lo_open=True)
        for i, d in enumerate(self.damping):
            check_range(f"{path}.damping[{i}]", d, 0.0, lo_open=True)


@dataclass
class GraspConfig:
    """The projected inverse dynamics controller of eqs. (19)-(27)."""
    # Minimum normal force per pad in the QP of eq. (27), newtons (>= 0).
    min_normal_force: float = 2.0

    def validate(self, path: str) -> None:
        check_range(f"{path}.min_normal_force", self.min_normal_force, 0.0)


@dataclass
class VisualizationConfig:
    """Meshcat options."""
    # Real-time rate when Meshcat is live (> 0).
    realtime_rate: float = 1.0
    # Publish period of the visualizer, seconds (> 0).
    publish_period_s: float = 1.0 / 32.0

    def validate(self, path: str) -> None:
        check_range(f"{path}.realtime_rate", self.realtime_rate, 0.0,
                    lo_open=True)
        check_range(f"{path}.publish_period_s", self.publish_period_s, 0.0,
                    lo_open=True)


# ---------------------------------------------------------------------------
# The whole scenario.
# ---------------------------------------------------------------------------

SCENARIO_KINDS = ("paper_1d", "world", "reach", "hold", "handover")


def _default_plant_config() -> MultibodyPlantConfig:
    return MultibodyPlantConfig(time_step=0.001,
                                discrete_contact_approximation="sap",
                                contact_model="hydroelastic_with_fallback")


@dataclass
class Scenario:
    """Everything one run needs.  See README.md for the format."""
    # The job: paper_1d, world, reach, hold or handover.
    kind: str = "paper_1d"
    # The seed of every random draw (>= 0); `--seed` overrides it.
    seed: int = 0
    # Simulated duration in seconds (> 0).
    duration_s: float = 3.0
    # The confidence estimator's window, delta and noise model.
    confidence: ConfidenceConfig = field(default_factory=ConfidenceConfig)
    # The switching rule used by `run`.
    rule: RuleConfig = field(default_factory=RuleConfig)
    # The rules compared by `montecarlo` (empty: just `rule`).
    montecarlo_rules: typing.List[RuleConfig] = field(default_factory=list)
    # The 1-D example (kind: paper_1d).
    example_1d: Example1dConfig = field(default_factory=Example1dConfig)
    # The MultibodyPlant: SAP at 1 ms by default.
    plant: MultibodyPlantConfig = field(default_factory=_default_plant_config)
    # The physical scene.
    world: WorldConfig = field(default_factory=WorldConfig)
    # The simulated person.
    operator: OperatorConfig = field(default_factory=OperatorConfig)
    # The motion capture.
    mocap: MocapConfig = field(default_factory=MocapConfig)
    # The virtual-object planner.
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    # The free-space joint impedance controller.
    impedance: ImpedanceConfig = field(default_factory=ImpedanceConfig)
    # The contact-phase controller.
    grasp: GraspConfig = field(default_factory=GraspConfig)
    # Meshcat.
    visualization: VisualizationConfig = field(
        default_factory=VisualizationConfig)

    def validate(self) -> "Scenario":
        """Check every field; raise ScenarioError naming the first bad one."""
        check_choice("kind", self.kind, SCENARIO_KINDS)
        check_range("seed", self.seed, 0, 2**32 - 1)
        check_range("duration_s", self.duration_s, 0.0, lo_open=True)
        self.confidence.validate("confidence")
        self.rule.validate("rule")
        names = [r.name for r in self.montecarlo_rules]
        if len(set(names)) != len(names):
            raise ScenarioError(f"montecarlo_rules has duplicate names: {names}")
        for i, rule in enumerate(self.montecarlo_rules):
            rule.validate(f"montecarlo_rules[{i}]")
        self.example_1d.validate("example_1d")
        check_range("plant.time_step", self.plant.time_step, 0.0)
        check_choice("plant.discrete_contact_approximation",
                     self.plant.discrete_contact_approximation,
                     ("", "tamsi", "sap", "similar", "lagged"))
        check_choice("plant.contact_model", self.plant.contact_model,
                     ("point", "hydroelastic", "hydroelastic_with_fallback"))
        self.world.validate("world")
        self.operator.validate("operator")
        self.mocap.validate("mocap")
        self.planner.validate("planner")
        self.impedance.validate("impedance")
        self.grasp.validate("grasp")
        self.visualization.validate("visualization")
        return self


# ---------------------------------------------------------------------------
# Loading.
# ---------------------------------------------------------------------------

def _type_name(tp) -> str:
    return getattr(tp, "__name__", str(tp).replace("typing.", ""))


def _check_keys(data, schema, path: str) -> None:
    """Walk raw YAML against the dataclass schema, so that an unknown key or
    a wrong type is reported with its full dotted path (yaml_load_typed's own
    messages name only the leaf)."""
    if dataclasses.is_dataclass(schema):
        if data is None:
            return
        if not isinstance(data, dict):
            raise ScenarioError(
                f"{path or 'scenario'} must be a mapping of fields; got "
                f"{type(data).__name__}")
        hints = typing.get_type_hints(schema)
        for key, value in data.items():
            if key not in hints:
                allowed = ", ".join(sorted(hints))
                where = f"{path}.{key}" if path else str(key)
                raise ScenarioError(
                    f"{where} is not a known field; allowed: {allowed}")
            _check_keys(value, hints[key], f"{path}.{key}" if path else key)
        return
    origin = typing.get_origin(schema)
    args = typing.get_args(schema)
    if origin is typing.Union:
        if data is None and type(None) in args:
            return
        inner = [a for a in args if a is not type(None)]
        if len(inner) == 1:
            _check_keys(data, inner[0], path)
        return
    if origin in (list, typing.List):
        if not isinstance(data, list):
            raise ScenarioError(f"{path} must be a list; got {data!r}")
        for i, item in enumerate(data):
            _check_keys(item, args[0], f"{path}[{i}]")
        return
    if schema is float:
        if isinstance(data, bool) or not isinstance(data, (int, float)):
            raise ScenarioError(f"{path} must be a number; got {data!r}")
    elif schema is int:
        if isinstance(data, bool) or not isinstance(data, int):
            raise ScenarioError(f"{path} must be an integer; got {data!r}")
    elif schema is bool:
        if not isinstance(data, bool):
            raise ScenarioError(f"{path} must be true or false; got {data!r}")
    elif schema is str:
        if not isinstance(data, str):
            raise ScenarioError(f"{path} must be a string; got {data!r}")
    # Other types (e.g. MultibodyPlantConfig) are bound C++ structs: their
    # keys are checked by yaml_load_typed itself.


def _load_one(scenario: Scenario, text: str, where: str,
              child_name: str | None = None) -> Scenario:
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as e:
        first = str(e).splitlines()[0] if str(e) else "syntax error"
        raise ScenarioError(f"{where}: invalid YAML: {first}") from None
    if child_name is not None:
        if not isinstance(raw, dict) or child_name not in raw:
            names = sorted(raw) if isinstance(raw, dict) else []
            raise ScenarioError(
                f"--scenario_name {child_name!r} is not in {where}; "
                f"allowed: {', '.join(map(str, names)) or '(none)'}")
        raw = raw[child_name]
    _check_keys(raw, Scenario, "")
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
                  seed: int | None = None) -> Scenario:
    """Load and validate a scenario.

    `filename` is a YAML file holding one scenario, or (with
    `scenario_name`) a map of named scenarios.  `scenario_text` is YAML
    applied on top (Drake's hardware_sim idiom), and `seed` overrides the
    seed.  Raises ScenarioError (one line, naming the field) on any problem.
    """
    scenario = Scenario()
    if filename is not None:
        path = Path(filename)
        if not path.is_file():
            raise ScenarioError(f"scenario file {str(path)!r} does not exist")
        scenario = _load_one(scenario, path.read_text(), str(path),
                             scenario_name)
    elif scenario_name is not None:
        raise ScenarioError("--scenario_name needs a scenario file")
    if scenario_text:
        scenario = _load_one(scenario, scenario_text, "--scenario_text")
    if seed is not None:
        scenario.seed = seed
    return scenario.validate()


def scenario_to_yaml(scenario: Scenario) -> str:
    """The scenario as YAML text (for writing beside a run's results)."""
    from pydrake.common.yaml import yaml_dump_typed
    return yaml_dump_typed(scenario)
