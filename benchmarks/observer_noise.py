"""The contact observer's noise model, by measurement (issue 24).

    python benchmarks/observer_noise.py [--seeds 0,1,2] [--ideal]
        [--scenario_text YAML] [--duration S]

Runs the hand-over with the fused rule (the observer wired; what it reads
before the touch does not depend on the rule) and prints, per seed, the
error of the observer's per-pad normal force f_n (N) against the plant's
true pad force along the pad's normal (ground truth, pad frame): in free
space before either pad touches (mean, std, largest |error|), and in the
first 50 ms after each pad touches (the signal: median f_n and true
force), and the 1 kHz observer update's CPU cost per tick (timed over
the run, `ContactObserver` calls).  The robot is the
scenario's (the realistic iiwa); --ideal applies robots/ideal.yaml.  Nothing asserts these numbers.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import drake_handover as dh
from drake_handover.scenario.loading import apply_scenario_text
from drake_handover.systems import contact_observer

REPO = Path(__file__).resolve().parents[1]
FUSED = ("rule: {name: fused, selector: confidence, evidence: fused, "
         "entry_threshold: 0.99, exit_threshold: 0.01}")


def _timed_update():
    """Wrap ContactObserver._update with a CPU timer; returns the list of
    per-call seconds."""
    calls = []
    original = contact_observer.ContactObserver._update

    def timed(self, context, state):
        t0 = time.process_time()
        original(self, context, state)
        calls.append(time.process_time() - t0)
    contact_observer.ContactObserver._update = timed
    return calls


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--ideal", action="store_true")
    ap.add_argument("--scenario_text", default="")
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--period", type=float, default=None,
                    help="the observer's period, s (default: the chain's)")
    a = ap.parse_args()
    if a.period:
        from drake_handover.chains import contact_evidence
        contact_evidence.OBSERVER_PERIOD = a.period
    calls = _timed_update()
    free_err, close_err, touch_rows = [], [], []
    for seed in [int(s) for s in a.seeds.split(",")]:
        sc = dh.load_scenario(str(REPO / "scenarios/handover.yaml"),
                              scenario_text=FUSED, seed=seed)
        if a.ideal:
            sc = apply_scenario_text(
                sc, (REPO / "robots/ideal.yaml").read_text(),
                "robots/ideal.yaml")
        if a.scenario_text:
            sc = apply_scenario_text(sc, a.scenario_text, "--scenario_text")
        station = dh.build(sc)
        sim = dh.make_simulator(station)
        m = dh.simulate(station, sim, duration_s=a.duration)
        t, f = station.log("normal_forces", sim)
        tw, w = station.log("true_wrenches", sim)
        n = min(len(t), len(tw))
        t, f, w = t[:n], f[:, :n], w[:, :n]
        true_n = np.stack([w[5], w[11]])          # pad-frame force z
        touching = np.linalg.norm(np.stack([w[3:6], w[9:12]]), axis=1) > \
            sc.metrics.touch_force_n
        first = [t[np.argmax(touching[i])] if touching[i].any() else np.inf
                 for i in range(2)]
        t0 = min(first)
        tp, ph = station.log("phase", sim)
        phase = np.interp(t, tp, ph[0])
        # Free space from 0.1 s (the arms' start transient: a wrist at
        # 6 rad/s in the first 12 ms) to 10 ms before the first touch; and
        # the closing phase alone (where the rules read the force).
        before = (t >= 0.1) & (t < t0 - 0.01)
        err = f[:, before] - true_n[:, before]
        free_err.append(err)
        closing = before & (np.abs(phase - 1.0) < 0.5)
        close_err.append(f[:, closing] - true_n[:, closing])
        line = [f"seed {seed}", f"touch {t0:.3f}",
                f"switch {m.get('switch_time_s')}",
                f"delay {m.get('detection_delay_s')}",
                f"success {m.get('success')}",
                "free err mean " + " ".join(f"{e:+.3f}" for e in
                                           err.mean(axis=1)),
                "std " + " ".join(f"{e:.3f}" for e in err.std(axis=1)),
                "max " + " ".join(f"{e:.2f}" for e in
                                  np.abs(err).max(axis=1))]
        for i in range(2):
            if np.isfinite(first[i]):
                for span in (0.01, 0.02, 0.04):
                    k = (t >= first[i] + span - 0.005) & (
                        t < first[i] + span + 0.005)
                    line.append(f"pad{i}+{span * 1e3:.0f}ms f_obs "
                                f"{np.median(f[i, k]):.2f} true "
                                f"{np.median(true_n[i, k]):.2f}")
        print(" | ".join(line), flush=True)
        touch_rows.append(line)
    e = np.concatenate(free_err, axis=1)
    print(f"ALL free space: mean {e.mean():+.3f} N, std {e.std():.3f} N, "
          f"rms {np.sqrt((e ** 2).mean()):.3f} N, p99.9 |e| "
          f"{np.quantile(np.abs(e), 0.999):.3f} N over {e.size} samples")
    e = np.concatenate(close_err, axis=1)
    print(f"ALL closing: mean {e.mean():+.3f} N, std {e.std():.3f} N, "
          f"rms {np.sqrt((e ** 2).mean()):.3f} N, max |e| "
          f"{np.abs(e).max():.3f} N over {e.size} samples")
    c = np.array(calls) * 1e6
    print(f"observer update: {len(c)} ticks, median {np.median(c):.1f} us, "
          f"mean {c.mean():.1f} us per tick")


if __name__ == "__main__":
    main()
