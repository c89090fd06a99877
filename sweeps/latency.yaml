# A small sweep: the latency axis of faults.yaml, the confidence rule only
# (a few minutes on 2 workers with 2 seeds).
#   drake-handover montecarlo scenarios/handover.yaml --seeds 2 \
#       --sweep sweeps/latency.yaml --workers 2 --out results/latency
rules: [posterior_hysteresis]
axes:
- name: latency
  values:
  - {label: 0 ms, override: "mocap: {latency_s: 0.0}"}
  - {label: 10 ms, override: "mocap: {latency_s: 0.01}"}
  - {label: 20 ms, override: "mocap: {latency_s: 0.02}"}
  - {label: 30 ms, override: "mocap: {latency_s: 0.03}"}
