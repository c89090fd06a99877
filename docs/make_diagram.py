"""Regenerate docs/diagram.svg: the hand-over's one diagram (the systems
behind metrics.json's loggers left out), drawn by Graphviz's `dot` from
Drake's GetGraphvizString.

    python docs/make_diagram.py [--scenario scenarios/handover.yaml]
                                [--out docs/diagram.svg] [--max_depth N]

Needs `dot` (Debian/Ubuntu: apt-get install graphviz).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def diagram_svg(scenario_path: Path, max_depth: int | None = None) -> bytes:
    """The SVG text of the hand-over diagram of `scenario_path`."""
    from drake_handover.jobs.handover import build_handover_diagram
    from drake_handover.scenario import load_scenario

    dot = shutil.which("dot")
    if dot is None:
        raise SystemExit("make_diagram: Graphviz's `dot` is not installed; "
                         "install it (apt-get install graphviz) and rerun")
    scenario = load_scenario(scenario_path)
    diagram, _ = build_handover_diagram(scenario, with_logs=False)
    text = (diagram.GetGraphvizString() if max_depth is None
            else diagram.GetGraphvizString(max_depth=max_depth))
    return subprocess.run([dot, "-Tsvg"], input=text.encode(),
                          capture_output=True, check=True).stdout


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scenario", type=Path,
                   default=REPO / "scenarios" / "handover.yaml")
    p.add_argument("--out", type=Path, default=REPO / "docs" / "diagram.svg")
    p.add_argument("--max_depth", type=int, default=None,
                   help="levels of sub-diagrams drawn (default: all)")
    args = p.parse_args(argv)
    args.out.write_bytes(diagram_svg(args.scenario, args.max_depth))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
