"""Run the hand-over from Python and plot the confidence P and the mode.

    python examples/run_and_plot.py [--duration_s 9.5] [--out plot.png]

Loads the packaged `handover` scenario, builds its diagram, simulates it
(to the scenario's end, or for --duration_s simulated seconds), prints the
metrics a user looks at first and plots P of eq. (8) and the selector's
mode from the job's own logs.
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import drake_handover as dh  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration_s", type=float, default=None,
                        help="simulated seconds (default: to the end)")
    parser.add_argument("--out", default="run_and_plot.png")
    args = parser.parse_args()

    scenario = dh.load_scenario("handover")
    station = dh.build(scenario)
    simulator = dh.make_simulator(station)
    metrics = dh.simulate(station, simulator, duration_s=args.duration_s)
    for key in ("success", "switch_time_s", "detection_delay_s",
                "place_error_m", "sim_time_s"):
        print(f"{key}: {metrics[key]}")

    t, p = station.log("probability", simulator)
    _, mode = station.log("mode", simulator)
    fig, ax = plt.subplots(figsize=(8, 3))
    ax.plot(t, p[0], label="P of eq. (8)")
    ax.step(t, mode[0], where="post", label="mode (1 = contact)")
    ax.axhline(scenario.rule.entry_threshold, ls=":", color="k",
               label="delta_p")
    ax.set_xlabel("time (s)")
    ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(args.out)
    print(f"plot: {args.out}")


if __name__ == "__main__":
    main()
