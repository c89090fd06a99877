"""Scenario sections of the sensing and the switching: the confidence
estimator (eq. 8), the selector rules (eqs. 2, 9 and baselines), the paper's
1-D example (eqs. 10-11) and the motion capture.  Each field's doc comment
states what its `spec` allows (fields.py checks it).  The registries of
the choices (models, distances, selectors) are the code's own, read here:
`confidence.probability.MODELS` and `DISTANCES`, `confidence.rules.KINDS`.
Layer: bottom (with those registries).
"""

import typing
from dataclasses import dataclass

from drake_handover.confidence.probability import DISTANCES, MODELS
from drake_handover.confidence.rules import KINDS as SELECTOR_RULES
from drake_handover.errors import check_choice, fail
from drake_handover.scenario.fields import spec

CRITERIA = ("per_pad", "joint_6d")

# The estimators keep a window of samples per seed (250 seeds per Monte
# Carlo chunk): 10 000 samples are 10 s at 1 kHz and 40 MB per chunk in 2-D.
_SAMPLES_WHY = "samples kept per seed: 10 s at 1 kHz"
# Every rule and every case is a whole simulation per seed.
_RUNS_WHY = "each one is a simulation per seed"


@dataclass
class ConfidenceConfig:
    """The windowed confidence estimator of eq. (8)."""
    # T_k: the number of valid samples in the window (>= 2; at most 10000).
    window: int = spec(30, ge=2, cap=10_000, why=_SAMPLES_WHY,
                       unit="samples")
    # delta: the contact distance threshold of eqs. (2) and (8), in metres (> 0).
    delta: float = spec(0.02, gt=0, unit="m")
    # sigma~ per axis of the relative vector (>= 0); None derives it from the
    # sensors' noise, sqrt(sigma_system^2 + sigma_agent^2).
    noise_std: typing.Optional[float] = spec(None, ge=0)
    # Estimate sigma~ from the window's sample covariance instead (needs
    # window > d, and noise_std: null).
    estimate_noise: bool = False
    # Outlier gate k: reject a sample farther than k*sigma~ from the window
    # median (>= 0; 0 disables).
    outlier_gate: float = spec(0.0, ge=0)
    # A window that has had no valid sample for this long, in seconds, is
    # stale: it is emptied and refills while P is held (>= 0; 0 never).
    max_age_s: float = spec(0.0, ge=0)
    # Size T_k by the evidence: at least ceil((r sigma~ / delta)^2) samples, delta = r window-mean stds (>= 0; 0 off).
    evidence_ratio: float = spec(0.0, ge=0)
    # The staleness law: the distance walks this much per sqrt(s) without a valid sample, m/sqrt(s) (>= 0; 0 off).
    drift_std: float = spec(0.0, ge=0)
    # The normal gap's contact set [-delta, press_delta]: a pad pressing into its face up to this is in contact, metres (>= 0; 0: |gap| <= delta).
    press_delta: float = spec(0.0, ge=0)
    # The hand-over's criterion: per_pad (d = 3 per pad, P = min of the
    # pads' P) or joint_6d (both pads stacked, d = 6).
    criterion: str = spec("per_pad", choices=CRITERIA)
    # The per_pad criterion's contact distance: point (pad - grab point,
    # d = 3) or normal_gap (the signed gap along the pad's normal, d = 1).
    distance: str = spec("point", choices=tuple(DISTANCES))
    # The mocap latency the hand-over's estimator assumes, in seconds
    # (>= 0): the pads' FK are compared with each mocap sample at that
    # sample's time; None = the mocap's configured latency (calibrated).
    latency_s: typing.Optional[float] = spec(None, ge=0)

    def constraints(self, path: str) -> None:
        # The one noise rule (confidence.noise_std_for): noise_std, else the
        # window's estimate, else the sensors' sigma; never both set.
        if self.estimate_noise and self.noise_std is not None:
            fail(f"{path}.noise_std", self.noise_std,
                 f"null when {path}.estimate_noise is true (they cannot both "
                 f"be set: {path}.estimate_noise: true needs "
                 f"{path}.noise_std: null)")


@dataclass
class RuleConfig:
    """One switching rule: the paper's criterion (eq. 9) or a baseline."""
    # A short name for tables and plots.
    name: str = "posterior_hysteresis"
    # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
    selector: str = spec("confidence", choices=SELECTOR_RULES)
    # For selector=confidence: paper_normal, paper_chi, posterior or trend.
    model: str = spec("posterior", choices=MODELS)
    # For model=trend: its own window length in samples (>= 3; at most
    # 10000); None = confidence.window.
    trend_window: typing.Optional[int] = spec(None, ge=3, cap=10_000,
                                              why=_SAMPLES_WHY)
    # delta_p: enter contact when P > entry_threshold; in (0, 1).
    entry_threshold: float = spec(0.99, gt=0, lt=1)
    # delta_p_exit: leave contact when P <= exit_threshold; in [0, entry_threshold].
    # Equal to entry_threshold is the paper's rule exactly.
    exit_threshold: float = spec(0.5, ge=0, le="entry_threshold")
    # Minimum time in a mode before the next switch, in seconds (>= 0).
    min_dwell_s: float = spec(0.0, ge=0)
    # For selector=debounce: consecutive samples within delta needed (>= 1).
    debounce_samples: int = spec(10, ge=1)
    # For selector=moving_average: samples averaged (>= 1; at most 10000).
    moving_average_samples: int = spec(30, ge=1, cap=10_000, why=_SAMPLES_WHY)


@dataclass
class Example1dCase:
    """One case of the 1-D example: a rule and a noise level."""
    # A short name for the case (used in metrics and figure panels).
    name: str = "noisy_confidence"
    # The name of a rule in Example1dConfig.rules.
    rule: str = "posterior_hysteresis"
    # Measurement noise std on both x and x^e (>= 0).
    noise_std: float = spec(0.007, ge=0)


@dataclass
class Example1dConfig:
    """The 1-D system of eq. (10) and agent of eq. (11)."""
    # x(0) of eq. (10), in [-10, 10].
    x0: float = spec(0.1, ge=-10, le=10)
    # x^e(0) of eq. (11), in [-10, 10].
    xe0: float = spec(0.0, ge=-10, le=10)
    # Agent velocity of eq. (11), x^e' (per second), in [-10, 10].
    agent_velocity: float = spec(0.1, ge=-10, le=10)
    # Sensor sampling period in seconds, in (0, 1].
    sample_period_s: float = spec(0.001, gt=0, le=1)
    # Measurement noise std on x and x^e, for Monte Carlo and the default
    # case (>= 0).
    noise_std: float = spec(0.007, ge=0)
    # Monte Carlo only: probability that a sample of x is wrong, in [0, 1].
    outlier_probability: float = spec(0.0, ge=0, le=1)
    # Monte Carlo only: a wrong sample's error, +-this in metres with a
    # random sign (>= 0).
    outlier_magnitude: float = spec(0.1, ge=0)
    # The rules the cases may name (Monte Carlo uses montecarlo_rules);
    # unique names, at most 64.
    rules: typing.List[RuleConfig] = spec(
        [], unique="name", max_length=64, why=_RUNS_WHY)
    # The cases `run` simulates (Fig. 2 has four); empty: one case with the
    # scenario's `rule` at noise_std.  Unique names, at most 64.
    cases: typing.List[Example1dCase] = spec(
        [], unique="name", max_length=64, why=_RUNS_WHY)

    def constraints(self, path: str) -> None:
        names = [r.name for r in self.rules]
        for i, case in enumerate(self.cases):
            check_choice(f"{path}.cases[{i}].rule", case.rule, names)


@dataclass
class MocapConfig:
    """The motion-capture sensor (mocap.py).  The encoders behind the pads'
    forward kinematics are the robot's (robot.encoder_noise_std)."""
    # Sampling rate in Hz (> 0); 240 in the paper.
    rate_hz: float = spec(240.0, gt=0)
    # Gaussian noise std per axis on each marker, metres (>= 0).
    noise_std: float = spec(0.001, ge=0, unit="m")
    # Marker offset inside the box from each grab face, metres (>= 0); 0.17 in the paper.
    marker_offset: float = spec(0.17, ge=0, unit="m")
    # Pure latency, seconds (>= 0), rounded to whole samples.
    latency_s: float = spec(0.0, ge=0)
    # Std of the measured box orientation per axis, radians (>= 0); it moves the grab points.
    orientation_noise_std: float = spec(0.0, ge=0, unit="rad")
    # A marker is occluded while an end-effector pad is within this distance, metres (>= 0).
    occlusion_radius: float = spec(0.25, ge=0, unit="m")
    # Probability that an occluded marker's sample drops out, in [0, 1].
    occlusion_probability: float = spec(0.3, ge=0, le=1)
    # Probability that any sample is wrong (an outlier), in [0, 1].
    outlier_probability: float = spec(0.0, ge=0, le=1)
    # Extra outlier probability while occluded (Fig. 5), in [0, 1].
    occlusion_outlier_probability: float = spec(0.0, ge=0, le=1)
    # Size of a wrong sample's error, metres (>= 0), in a uniformly random direction.
    outlier_magnitude: float = spec(0.03, ge=0, unit="m")

    #: Keys that moved to another section: the loader names the new one.
    MOVED = {"encoder_noise_std": ("robot.encoder_noise_std",
                                   "radians, >= 0")}
