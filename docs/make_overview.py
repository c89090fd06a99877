"""Regenerate docs/overview.png: the hand-over's diagram block by block, at
README width (the full diagram, every port, is docs/diagram.svg).

    python docs/make_overview.py [--out docs/overview.png]

Each block names the systems of the real diagram it stands for; the script
builds the hand-over diagram and fails if one of those names is not in it,
so the picture cannot drift from the code.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

#: Columns and rows of the grid (the canvas is 12 x 5.2 units).
COLS, ROWS = (0.2, 3.2, 6.2, 9.2), (3.9, 2.0, 0.1)
W, H = 2.6, 1.15

#: (key, title, the real systems it stands for, x, y, width, colour).
BLOCKS = (
    ("mocap", "mocap, 240 Hz\nnoise, latency,\nocclusion, outliers",
     ("mocap",), COLS[0], ROWS[0], W, "#fde9d9"),
    ("estimator", "estimator: P of eq. (8)\nper pad, against the\n"
     "time-aligned pads' FK", ("pad_history", "confidence_estimator"),
     COLS[1], ROWS[0], W, "#e2f0d9"),
    ("selector", "selector: eq. (9),\nhysteresis (or a\nbaseline, eq. 2)",
     ("selector", "control_switch"), COLS[2], ROWS[0], W, "#e2f0d9"),
    ("fk", "pads' FK\non the encoders", ("pad_forward_kinematics",),
     COLS[0], ROWS[1], W, "#fde9d9"),
    ("supervisor", "phase supervisor: close,\nhold, lift, carry, place,\n"
     "release, retreat", ("phase_supervisor",), COLS[1], ROWS[1], W,
     "#efe3f5"),
    ("free", "free space, u2: virtual\nobject (eqs. 14-16), IK,\n"
     "impedance (eq. 18)", ("virtual_object_planner", "centralized_ik",
                           "joint_impedance"), COLS[2], ROWS[1], W,
     "#fff2cc"),
    ("contact", "contact, u1: projected\ninverse dynamics\n"
     "(eqs. 19-27, QP)", ("projected_inverse_dynamics",
                          "pad_wrench_observer"), COLS[3], ROWS[1], W,
     "#fff2cc"),
    ("world", "world: MultibodyPlant + SceneGraph: two iiwa14 arms, the "
     "box, the table, the person", ("plant", "scene_graph", "operator"),
     COLS[0], ROWS[2], COLS[2] + W - COLS[0], "#d9e7f5"),
    ("truth", "ground truth ->\nmetrics.json (never\nread by a controller)",
     ("pad_wrench_sensor",), COLS[3], ROWS[2], W, "#eeeeee"),
)


def _box(key):
    for k, _, _, x, y, w, _ in BLOCKS:
        if k == key:
            return x, y, w


def top(key, f=0.5):
    x, y, w = _box(key)
    return (x + f * w, y + H)


def bottom(key, f=0.5):
    x, y, w = _box(key)
    return (x + f * w, y)


def left(key, f=0.5):
    x, y, _ = _box(key)
    return (x, y + f * H)


def right(key, f=0.5):
    x, y, w = _box(key)
    return (x + w, y + f * H)


GAP_X = COLS[2] + W + 0.2       # the lane between the last two columns

#: (points of the path, label, dashed): the arrow ends at the last point.
ARROWS = (
    ((left("world", 0.8), (0.08, ROWS[2] + 0.8 * H),
      (0.08, ROWS[0] + 0.3 * H), left("mocap", 0.3)), "box,\nperson",
     False),
    ((top("world", 0.14), bottom("fk", 0.5)), "encoders", False),
    ((right("mocap"), left("estimator")), "grab points", False),
    ((top("fk", 0.8), bottom("estimator", 0.2)), "pads", False),
    ((right("estimator"), left("selector")), "P", False),
    ((bottom("selector", 0.3), right("supervisor", 0.55)), "mode", False),
    ((top("supervisor", 0.6), left("selector", 0.1)), "release\noverride",
     False),
    ((right("supervisor"), left("free")), "object\ntrajectory", False),
    ((bottom("supervisor", 0.8), (COLS[2] + 0.5 * W, ROWS[1] - 0.3),
      bottom("contact", 0.3)), "", False),
    ((top("free", 0.6), bottom("selector", 0.6)), "u2", False),
    ((top("contact", 0.4), right("selector", 0.25)), "u1", False),
    ((right("selector", 0.75), (GAP_X, ROWS[0] + 0.75 * H),
      (GAP_X, ROWS[2] + 0.75 * H), right("world", 0.75)), "arm torques",
     False),
    ((right("world", 0.3), left("truth", 0.3)), "", True),
)


def check_names() -> None:
    """Fail unless every block's systems are in the hand-over diagram."""
    from drake_handover.jobs.handover import build_handover_diagram
    from drake_handover.scenario import load_scenario
    diagram, _ = build_handover_diagram(load_scenario("handover"),
                                        with_logs=False)
    names = {s.get_name() for s in diagram.GetSystems()}
    missing = [n for _, _, systems, *_ in BLOCKS for n in systems
               if n not in names]
    if missing:
        raise SystemExit(f"make_overview: not in the diagram: {missing}")


def draw(out: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyBboxPatch

    fig, ax = plt.subplots(figsize=(12, 5.6))
    ax.set_xlim(0, 12)
    ax.set_ylim(0, 5.3)
    ax.set_axis_off()
    for key, title, systems, x, y, w, colour in BLOCKS:
        ax.add_patch(FancyBboxPatch((x, y), w, H,
                                    boxstyle="round,pad=0.02,rounding_size=0.1",
                                    fc=colour, ec="#555555", lw=1.0))
        ax.text(x + w / 2, y + H / 2 + 0.16, title, ha="center",
                va="center", fontsize=9.5)
        names = ", ".join(systems)
        if len(names) > 36:
            names = ",\n".join(systems)
        ax.text(x + w / 2, y + 0.06, names, ha="center",
                va="bottom", fontsize=6.5, family="monospace",
                color="#444444")
    for points, label, dashed in ARROWS:
        style = dict(color="#333333", lw=1.1, ls="--" if dashed else "-")
        for a, b in zip(points[:-2], points[1:-1]):
            ax.plot([a[0], b[0]], [a[1], b[1]], **style)
        ax.annotate("", xy=points[-1], xytext=points[-2],
                    arrowprops=dict(arrowstyle="-|>", mutation_scale=12,
                                    shrinkA=0, shrinkB=1, **style))
        if label:
            a, b = points[len(points) // 2 - 1], points[len(points) // 2]
            ax.text((a[0] + b[0]) / 2, (a[1] + b[1]) / 2, label,
                    fontsize=8, ha="center", va="center", color="#222222",
                    bbox=dict(fc="white", ec="none", alpha=0.9, pad=0.6))
    ax.set_title("The hand-over diagram, block by block (every system and "
                 "port: docs/diagram.svg)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=80)
    plt.close(fig)
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", default=str(REPO / "docs" / "overview.png"))
    args = p.parse_args(argv)
    check_names()
    print(draw(Path(args.out)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
