"""Reusable sub-diagrams between systems/ and the jobs.

Each `add_*` takes a DiagramBuilder (and the scenario and the ports it
needs), adds its systems and returns a small dataclass of named systems
and ports, in the style of Drake's MakeHardwareStation:

  add_world            chains/world.py        World
  add_free_space_chain chains/free_space.py   FreeSpaceChain (u2)
  add_contact_chain    chains/contact.py      ContactChain (u1)
  add_switching        chains/switching.py    Switching (estimator, selector)
  add_ground_truth     chains/ground_truth.py GroundTruth (sensor, loggers)

Layer: chains.  Imports systems, numerics and the bottom layer; the jobs
(drake_handover/jobs/) compose these.
"""

from drake_handover.chains.contact import ContactChain, add_contact_chain
from drake_handover.chains.free_space import (FreeSpaceChain,
                                              add_centralized_ik,
                                              add_free_space_chain)
from drake_handover.chains.ground_truth import GroundTruth, add_ground_truth
from drake_handover.chains.switching import Switching, add_switching
from drake_handover.chains.station import World, add_world

__all__ = ["ContactChain", "FreeSpaceChain", "GroundTruth", "Switching",
           "World", "add_centralized_ik", "add_contact_chain",
           "add_free_space_chain", "add_ground_truth", "add_switching",
           "add_world"]
