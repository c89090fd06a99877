# The paper's 1-D example (eqs. 10-11, Fig. 2) and its Monte Carlo.
#   drake-handover run scenarios/paper_1d.yaml --out results/paper_1d
#   drake-handover montecarlo scenarios/paper_1d.yaml --seeds 1000 --out results/mc1d
# The job this scenario runs: paper_1d, world, reach, hold, handover or takeback.
kind: paper_1d
# The seed of every random draw (>= 0).
seed: 0
# The simulated time limit, s.
duration_s: 3.0
# The confidence estimator's window, delta and noise model.
confidence:
  # T_k: the number of valid samples in the window (>= 2; at most 10000).
  window: 30
  # delta: the contact distance threshold of eqs. (2) and (8), in metres (> 0).
  delta: 0.02
  # sigma~ per axis of the relative vector (>= 0); None derives it from the sensors' noise, sqrt(sigma_system^2 + sigma_agent^2).
  noise_std: null
  # Estimate sigma~ from the window's sample covariance instead (needs window > d, and noise_std: null).
  estimate_noise: false
  # Outlier gate k: reject a sample farther than k*sigma~ from the window median (>= 0; 0 disables).
  outlier_gate: 0.0
# The switching rule used by `run`.
rule:
  # A short name for tables and plots.
  name: posterior_hysteresis
  # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
  selector: confidence
  # For selector=confidence: paper_normal, paper_chi, posterior or trend.
  model: posterior
  # delta_p: enter contact when P > entry_threshold; in (0, 1).
  entry_threshold: 0.99
  # delta_p_exit: leave contact when P <= exit_threshold; in [0, entry_threshold]. Equal to entry_threshold is the paper's rule exactly.
  exit_threshold: 0.5
# The 1-D example (kind: paper_1d).
example_1d:
  # x(0) of eq. (10), in [-10, 10].
  x0: 0.1
  # x^e(0) of eq. (11), in [-10, 10].
  xe0: 0.0
  # Agent velocity of eq. (11), x^e' (per second), in [-10, 10].
  agent_velocity: 0.1
  # Sensor sampling period in seconds, in (0, 1].
  sample_period_s: 0.001
  # Measurement noise std on x and x^e, for Monte Carlo and the default case (>= 0).
  noise_std: 0.007
  # The rules the cases may name (Monte Carlo uses montecarlo_rules); unique names, at most 64.
  rules:
    # A short name for tables and plots.
    - name: threshold
      # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
      selector: threshold
    # A short name for tables and plots.
    - name: posterior_hysteresis
      # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
      selector: confidence
      # For selector=confidence: paper_normal, paper_chi, posterior or trend.
      model: posterior
      # delta_p: enter contact when P > entry_threshold; in (0, 1).
      entry_threshold: 0.99
      # delta_p_exit: leave contact when P <= exit_threshold; in [0, entry_threshold]. Equal to entry_threshold is the paper's rule exactly.
      exit_threshold: 0.5
  # The cases `run` simulates (Fig. 2 has four); empty: one case with the scenario's `rule` at noise_std. Unique names, at most 64.
  cases:
    - {name: noiseless_eq2, rule: threshold, noise_std: 0.0}
    - {name: noiseless_eq9, rule: posterior_hysteresis, noise_std: 0.0}
    - {name: noisy_eq2, rule: threshold, noise_std: 0.007}
    - {name: noisy_eq9, rule: posterior_hysteresis, noise_std: 0.007}
# The rules compared by `montecarlo` (empty: just `rule`); unique names, at most 64.
montecarlo_rules:
  # A short name for tables and plots.
  - name: threshold
    # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
    selector: threshold
  # A short name for tables and plots.
  - name: debounce
    # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
    selector: debounce
    # For selector=debounce: consecutive samples within delta needed (>= 1).
    debounce_samples: 10
  # A short name for tables and plots.
  - name: moving_average
    # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
    selector: moving_average
    # For selector=moving_average: samples averaged (>= 1; at most 10000).
    moving_average_samples: 30
  # A short name for tables and plots.
  - name: paper_normal
    # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
    selector: confidence
    # For selector=confidence: paper_normal, paper_chi, posterior or trend.
    model: paper_normal
    # delta_p: enter contact when P > entry_threshold; in (0, 1).
    entry_threshold: 0.99
    # delta_p_exit: leave contact when P <= exit_threshold; in [0, entry_threshold]. Equal to entry_threshold is the paper's rule exactly.
    exit_threshold: 0.99
  # A short name for tables and plots.
  - name: paper_chi
    # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
    selector: confidence
    # For selector=confidence: paper_normal, paper_chi, posterior or trend.
    model: paper_chi
    # delta_p: enter contact when P > entry_threshold; in (0, 1).
    entry_threshold: 0.99
    # delta_p_exit: leave contact when P <= exit_threshold; in [0, entry_threshold]. Equal to entry_threshold is the paper's rule exactly.
    exit_threshold: 0.99
  # A short name for tables and plots.
  - name: posterior
    # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
    selector: confidence
    # For selector=confidence: paper_normal, paper_chi, posterior or trend.
    model: posterior
    # delta_p: enter contact when P > entry_threshold; in (0, 1).
    entry_threshold: 0.99
    # delta_p_exit: leave contact when P <= exit_threshold; in [0, entry_threshold]. Equal to entry_threshold is the paper's rule exactly.
    exit_threshold: 0.99
  # A short name for tables and plots.
  - name: posterior_hysteresis
    # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
    selector: confidence
    # For selector=confidence: paper_normal, paper_chi, posterior or trend.
    model: posterior
    # delta_p: enter contact when P > entry_threshold; in (0, 1).
    entry_threshold: 0.99
    # delta_p_exit: leave contact when P <= exit_threshold; in [0, entry_threshold]. Equal to entry_threshold is the paper's rule exactly.
    exit_threshold: 0.5
  # A short name for tables and plots.
  - name: trend_120_hysteresis
    # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
    selector: confidence
    # For selector=confidence: paper_normal, paper_chi, posterior or trend.
    model: trend
    # For model=trend: its own window length in samples (>= 3; at most 10000); None = confidence.window.
    trend_window: 120
    # delta_p: enter contact when P > entry_threshold; in (0, 1).
    entry_threshold: 0.99
    # delta_p_exit: leave contact when P <= exit_threshold; in [0, entry_threshold]. Equal to entry_threshold is the paper's rule exactly.
    exit_threshold: 0.5
  # A short name for tables and plots.
  - name: trend_200_hysteresis
    # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
    selector: confidence
    # For selector=confidence: paper_normal, paper_chi, posterior or trend.
    model: trend
    # For model=trend: its own window length in samples (>= 3; at most 10000); None = confidence.window.
    trend_window: 200
    # delta_p: enter contact when P > entry_threshold; in (0, 1).
    entry_threshold: 0.99
    # delta_p_exit: leave contact when P <= exit_threshold; in [0, entry_threshold]. Equal to entry_threshold is the paper's rule exactly.
    exit_threshold: 0.5
  # A short name for tables and plots.
  - name: trend_300_hysteresis
    # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
    selector: confidence
    # For selector=confidence: paper_normal, paper_chi, posterior or trend.
    model: trend
    # For model=trend: its own window length in samples (>= 3; at most 10000); None = confidence.window.
    trend_window: 300
    # delta_p: enter contact when P > entry_threshold; in (0, 1).
    entry_threshold: 0.99
    # delta_p_exit: leave contact when P <= exit_threshold; in [0, entry_threshold]. Equal to entry_threshold is the paper's rule exactly.
    exit_threshold: 0.5
  # A short name for tables and plots.
  - name: trend_250_p9999
    # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
    selector: confidence
    # For selector=confidence: paper_normal, paper_chi, posterior or trend.
    model: trend
    # For model=trend: its own window length in samples (>= 3; at most 10000); None = confidence.window.
    trend_window: 250
    # delta_p: enter contact when P > entry_threshold; in (0, 1).
    entry_threshold: 0.9999
    # delta_p_exit: leave contact when P <= exit_threshold; in [0, entry_threshold]. Equal to entry_threshold is the paper's rule exactly.
    exit_threshold: 0.5
