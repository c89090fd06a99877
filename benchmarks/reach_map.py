"""Where can both arms grasp the box?  Counts per arm mount.

    python benchmarks/reach_map.py [--scenario handover] [--mount_x X ...]
        [--seed N]

For each mount x (the two bases at [x, +-0.4, 0]; default: the scenario's
own mounts), the two-pad grasp IK (`control/grasp_ik.py`, the planner's
reach check, at a 1 cm standoff, from the planner's guesses) is asked for three seeded sets of stops
around the scenario's intercept prior (`planner.intercept_xyz`, else
`operator.handover_xyz`), with the box's grab axis along world y or turned:

  * random: 120 stops uniform in a +-15 cm box, not turned;
  * turned: 60 stops uniform in +-4/+-4/+-3 cm (the default draw), turned
    20-25 deg about z either way;
  * axes:   60 stops 13-17 cm off the prior along one axis (+-x, +-y, +-z,
    10 each), not turned.

It prints one row per mount: how many of each set are reachable, and the
first few that are not.  Nothing asserts these numbers.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from drake_handover import load_scenario
from drake_handover.control.grasp_ik import solve_grasp
from drake_handover.scene.plant import make_arms_plant


def stop_sets(rng):
    """{name: [(offset (3,), yaw deg), ...]} (module doc)."""
    random = [(rng.uniform(-0.15, 0.15, 3), 0.0) for _ in range(120)]
    turned = [(rng.uniform([-0.04, -0.04, -0.03], [0.04, 0.04, 0.03]),
               sign * rng.uniform(20.0, 25.0))
              for sign in (-1, 1) for _ in range(30)]
    axes = [(np.eye(3)[a] * sign * rng.uniform(0.13, 0.17), 0.0)
            for a in range(3) for sign in (-1, 1) for _ in range(10)]
    return {"random": random, "turned": turned, "axes": axes}


def unreachable(scenario, prior, stops):
    """The stops of `stops` the grasp IK finds no posture for."""
    arms = make_arms_plant(scenario)
    half = scenario.world.box_size[1] / 2
    # The planner's guesses: the start posture, then the grasp at the prior.
    at_prior = solve_grasp(arms.plant, arms.left_pad, arms.right_pad, prior,
                           [0.0, 1.0, 0.0], half, 0.01, arms.q0)
    guesses = arms.q0 if at_prior is None else np.vstack([arms.q0, at_prior])
    bad = []
    for offset, yaw in stops:
        a = np.radians(yaw)
        q = solve_grasp(arms.plant, arms.left_pad, arms.right_pad,
                        prior + offset, [-np.sin(a), np.cos(a), 0.0], half,
                        0.01, guesses)
        if q is None:
            bad.append((np.round(offset, 2).tolist(), round(yaw)))
    return bad


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="handover")
    ap.add_argument("--mount_x", type=float, nargs="*", default=None,
                    help="base x of both arms, m (default: the scenario's)")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    scenario = load_scenario(args.scenario)
    cfg = scenario.planner
    prior = np.asarray(cfg.intercept_xyz if cfg.intercept_xyz is not None
                       else scenario.operator.handover_xyz, float)
    sets = stop_sets(np.random.default_rng(args.seed))
    mounts = args.mount_x if args.mount_x else [None]
    print(f"prior {prior.tolist()} m; box {scenario.world.box_size} m")
    print("| mount x (m) | " + " | ".join(sets) + " | first unreachable |")
    print("|---|" + "---|" * (len(sets) + 1))
    for x in mounts:
        s = dataclasses.replace(scenario)
        w = s.world = dataclasses.replace(scenario.world)
        if x is not None:
            w.left_arm = dataclasses.replace(
                w.left_arm, xyz=[x] + list(w.left_arm.xyz[1:]))
            w.right_arm = dataclasses.replace(
                w.right_arm, xyz=[x] + list(w.right_arm.xyz[1:]))
        cells, worst = [], []
        for stops in sets.values():
            bad = unreachable(s, prior, stops)
            cells.append(f"{len(stops) - len(bad)}/{len(stops)}")
            worst += bad
        print(f"| {w.left_arm.xyz[0]:.2f} | " + " | ".join(cells)
              + f" | {worst[:3] or '-'} |", flush=True)


if __name__ == "__main__":
    main()
