# The paper's 1-D example (eqs. 10-11, Fig. 2) and its Monte Carlo.
#   drake-handover run scenarios/paper_1d.yaml --out results/paper_1d
#   drake-handover montecarlo scenarios/paper_1d.yaml --seeds 1000 --out results/mc1d
kind: paper_1d
seed: 0
# t_f of Fig. 2.
duration_s: 3.0
confidence:
  # T_k
  window: 30
  # delta of eqs. (2) and (8), metres.
  delta: 0.02
  # sigma~ derived from the sensors: sqrt(2) * 0.007.
  noise_std: null
  estimate_noise: false
  outlier_gate: 0.0
# The rule `run` uses when a case does not name one (Fig. 2 cases do).
rule:
  name: posterior_hysteresis
  selector: confidence
  model: posterior
  entry_threshold: 0.99
  exit_threshold: 0.5
example_1d:
  x0: 0.1
  xe0: 0.0
  agent_velocity: 0.1
  sample_period_s: 0.001
  noise_std: 0.007
  rules:
    # Eq. (2): contact iff the latest measured distance <= delta.
    - name: threshold
      selector: threshold
    # Eq. (9), corrected per NOTES.md: enter at P > 0.99, leave at P <= 0.5.
    - name: posterior_hysteresis
      selector: confidence
      model: posterior
      entry_threshold: 0.99
      exit_threshold: 0.5
  cases:
    - {name: noiseless_eq2, rule: threshold, noise_std: 0.0}
    - {name: noiseless_eq9, rule: posterior_hysteresis, noise_std: 0.0}
    - {name: noisy_eq2, rule: threshold, noise_std: 0.007}
    - {name: noisy_eq9, rule: posterior_hysteresis, noise_std: 0.007}
# The rules `montecarlo` compares (noise: example_1d.noise_std).
montecarlo_rules:
  - name: threshold
    selector: threshold
  - name: debounce
    selector: debounce
    debounce_samples: 10
  - name: moving_average
    selector: moving_average
    moving_average_samples: 30
  # The paper's rule exactly (exit = entry) under each probability model.
  - name: paper_normal
    selector: confidence
    model: paper_normal
    entry_threshold: 0.99
    exit_threshold: 0.99
  - name: paper_chi
    selector: confidence
    model: paper_chi
    entry_threshold: 0.99
    exit_threshold: 0.99
  - name: posterior
    selector: confidence
    model: posterior
    entry_threshold: 0.99
    exit_threshold: 0.99
  - name: posterior_hysteresis
    selector: confidence
    model: posterior
    entry_threshold: 0.99
    exit_threshold: 0.5
  # The motion-compensated eq. (8) (trend.py): a least-squares line over its
  # own window, P for the distance now.  Its endpoint variance is ~4/W of
  # sigma~^2 against 1/T for the mean, so W > T; it has no half-window lag.
  - name: trend_120_hysteresis
    selector: confidence
    model: trend
    trend_window: 120
    entry_threshold: 0.99
    exit_threshold: 0.5
  - name: trend_200_hysteresis
    selector: confidence
    model: trend
    trend_window: 200
    entry_threshold: 0.99
    exit_threshold: 0.5
  - name: trend_300_hysteresis
    selector: confidence
    model: trend
    trend_window: 300
    entry_threshold: 0.99
    exit_threshold: 0.5
  # The winner (issue 10's 1-D goal): the trend model with delta_p set
  # from the false-contact budget.  An unbiased estimate of the distance
  # *now* says "inside" at the tick the truth reaches delta with
  # probability 1 - delta_p, and the ticks before add to it (a repeated
  # test) as does the line's bias on a decelerating approach
  # (e'' W^2 / 12 = 0.5 sigma at W = 250); 1 - delta_p = 1e-4 leaves a
  # factor 10 for both under the 1e-3 goal.  W = 250 buys back the margin
  # z = 3.72 sigma costs: sigma~ sqrt(4/W) = 1.25 mm, 3.72 x 1.25 mm at
  # 0.12 m/s = 39 ms less the bias (docs/paper_reading.md).
  - name: trend_250_p9999
    selector: confidence
    model: trend
    trend_window: 250
    entry_threshold: 0.9999
    exit_threshold: 0.5
