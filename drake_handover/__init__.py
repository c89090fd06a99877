"""drake_handover: confidence-based contact transitions for a dual-arm
hand-over, as one Drake systems diagram.

Layers (each uses only those below it):
  scenario.py, results.py, plots.py, resources.py   config, output, data
  confidence.py, virtual_object.py, grasp.py        numerics (numpy/scipy)
  systems/                                          one LeafSystem per block
  example_1d.py, world.py, reach.py, hold.py,
  handover.py                                       diagrams
  montecarlo.py                                     many seeds
  cli.py                                            the command line
"""

__version__ = "0.1.0"
