"""drake_handover: confidence-based contact transitions for a dual-arm
hand-over, as one Drake systems diagram.

Layers (each uses only those below it):
  scenario.py, results.py, plots.py                 typed config, output
  confidence.py, virtual_object.py, grasp.py,
  models.py, ground_truth.py                        numerics, models, truth
  systems/                                          one LeafSystem per block
  chains/                                           sub-diagrams (add_*)
  jobs/ (paper_1d, world, reach, hold, handover)    one diagram per kind
  runner.py                                         the one simulation runner
  montecarlo.py                                     many seeds
  cli.py                                            the command line
"""

from pathlib import Path

__version__ = "0.1.0"

#: The repository's models/ folder (registered as package://drake_handover).
MODELS_DIR = Path(__file__).resolve().parents[1] / "models"
#: The repository's scenarios/ folder.
SCENARIOS_DIR = Path(__file__).resolve().parents[1] / "scenarios"
