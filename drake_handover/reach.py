"""The reach job (issue 4): the free-space phase of the hand-over.

The person carries the box in; the mocap sees it; the virtual-object planner
(eqs. 14-16, systems/virtual_object.py) turns it into desired pad motions;
the centralised IK (systems/ik.py) turns those into q_d, qd_d, qdd_d for
both arms at once; the joint impedance controller (eq. 18,
systems/impedance.py) tracks them on the simulated arms.  The pads stop at
`planner.standoff` from the faces: no contact controller here.

Layer: diagram.
"""

from __future__ import annotations

import numpy as np

from pydrake.multibody.parsing import LoadModelDirectives, ProcessModelDirectives
from pydrake.planning import RobotDiagramBuilder

from drake_handover import world as world_mod
from drake_handover.scenario import Scenario

PAD_FRAMES = ("left_arm::pad_contact", "right_arm::pad_contact")


def make_robot_diagram(scenario: Scenario):
    """The IK's model: both arms (as in the world) plus the static scenery,
    in a RobotDiagram from a RobotDiagramBuilder (for the
    SceneGraphCollisionChecker).  Its positions are exactly [q_l, q_r].
    Returns (robot_diagram, (left_instance, right_instance))."""
    rdb = RobotDiagramBuilder(time_step=0.0)
    plant, parser = rdb.plant(), rdb.parser()
    parser.package_map().AddPackageXml(str(world_mod.PACKAGE_XML))
    left, right = world_mod._add_arms(plant, parser, scenario)
    ProcessModelDirectives(
        LoadModelDirectives(world_mod._directives_path(scenario)), plant,
        parser)
    plant.Finalize()
    assert plant.num_positions() == 14, "the IK model must hold only the arms"
    return rdb.Build(), (left, right)
