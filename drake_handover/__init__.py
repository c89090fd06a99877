"""drake_handover: confidence-based contact transitions for a dual-arm
hand-over, as one Drake systems diagram.

Layers (each uses only those below it):
  scenario/, results.py, plots.py, resources.py    config, output, data
  confidence.py, virtual_object.py, grasp.py,
  scene.py, ground_truth.py                         numerics, plant, truth
  systems/                                          one LeafSystem per block
  chains/                                           sub-diagrams (add_*)
  jobs/ (paper_1d, world, reach, hold, handover)    one diagram per kind
  runner.py                                         the one simulation runner
  montecarlo.py                                     many seeds
  cli.py                                            the command line
"""

__version__ = "0.1.0"
