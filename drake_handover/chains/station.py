"""The world sub-diagram: the plant and scene graph of the scenario, the
robots' state/actuation ports, the person, the encoders' FK, the mocap and
the Meshcat visualization.

    from drake_handover.chains import add_world
    builder = DiagramBuilder()
    world = add_world(builder, scenario)            # plant, scene graph, ports
    builder.Connect(my_controller.get_output_port(), world.robot_actuation)
    builder.Connect(world.robot_state, my_controller.get_input_port())

The robots' state everywhere is the arms-only plant's [q_l, q_r, v_l, v_r]
(28) and the actuation [tau_l, tau_r] (14).  `robot_state` is what the
encoders and the velocity estimate measure and `robot_actuation` what the
controllers command, before the drives (`robot:`, chains/robot.py); the
true state, `true_robot_state`, is for the ground truth only.  The models
themselves (arms, box, table, contact properties) are built by
drake_handover/scene/plant.py.

Layer: chains.  Imports systems, numerics and the bottom layer.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

import numpy as np

from pydrake.geometry import SceneGraph
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import Frame, ModelInstanceIndex
from pydrake.systems.framework import DiagramBuilder, InputPort, OutputPort
from pydrake.systems.primitives import Demultiplexer, MatrixGain

from drake_handover.chains.robot import add_robot_io, world_arm_urls
from drake_handover.scene.plant import (JOINT_NAMES, N_ARM, ArmsPlant, add_scene,
                                   make_arms_plant)
from drake_handover.scenario import Scenario
from drake_handover.systems.mocap import add_mocap as _add_mocap
from drake_handover.systems.operator import add_operator as _add_operator
from drake_handover.systems.pad_kinematics import add_pad_forward_kinematics
from drake_handover.systems.person_hands import add_person_hands

# ---------------------------------------------------------------------------
# The world diagram.
# ---------------------------------------------------------------------------

@dataclass
class World:
    """What `add_world` added, for controllers and diagrams to wire.

    Ports are those of systems inside the builder (not exported): connect
    them with `builder.Connect(...)`, or `builder.ExportOutput(...)`."""
    plant: MultibodyPlant
    scene_graph: SceneGraph
    # The controllers' own model of the two arms.
    arms: ArmsPlant
    left_arm: ModelInstanceIndex
    right_arm: ModelInstanceIndex
    box: ModelInstanceIndex
    box_body: Any
    table: ModelInstanceIndex
    # Frames of the world plant.
    left_pad: Frame
    right_pad: Frame
    grab_left: Frame
    grab_right: Frame
    marker_left: Frame
    marker_right: Frame
    place_target: Frame
    # Output: the robots' measured state [q_l, q_r, v_l, v_r] (28): the
    # encoders and the velocity estimate (robot:, chains/robot.py); every
    # controller and estimator reads this.
    robot_state: OutputPort
    # Output: the robots' true state (28), for the ground truth only.
    true_robot_state: OutputPort
    # Input: the robots' commanded actuation [tau_l, tau_r] (14), before
    # the drives (delay, torque noise, joint friction).
    robot_actuation: InputPort
    # The drives and encoders between them (chains/robot.py).
    robot_io: Any
    # Output: the box's free-body state [quat wxyz, p, w, v] (13).
    box_state: OutputPort
    # Output: every body's pose (the plant's body_poses port).
    body_poses: OutputPort
    # The simulated person and the mocap, when the scenario enables them
    # and their systems exist (else None).
    operator: Any = None
    mocap: Any = None
    # The person's hands (systems/person_hands.py), one PersonHands per
    # person, when the person is wired.
    hands: list = field(default_factory=list)
    # Meshcat objects, when visualization was added.
    meshcat: Any = None
    visualizer: Any = None
    overlays: Any = None
    # Named output ports of the optional systems, for diagrams:
    #   operator_hand_position (3), operator_holding_force (1),
    #   operator_released (1)                       when the person is wired;
    #   pad_positions (6), pad_normals (6)  FK of the encoders [left, right],
    #   mocap_grab_points (6), mocap_markers (6), mocap_valid (2),
    #   mocap_all_valid (1)                         when the mocap is wired.
    # The FK's and the mocap's are C++ Demultiplexer outputs (pad_fk_split,
    # mocap_split) of one vector each, so that reading them costs no Python
    # call: evaluate one on its own system's context
    # (`port.get_system().GetMyContextFromRoot(root)`), or use the
    # systems' own ports of the same names.
    ports: dict = field(default_factory=dict)

    @property
    def pads(self):
        return (self.left_pad, self.right_pad)

    @property
    def grabs(self):
        return (self.grab_left, self.grab_right)

    def pad_geometries(self):
        """([left pad GeometryIds], [right pad GeometryIds]): the pads'
        collision geometries (named `pad` in the arm model)."""
        inspector = self.scene_graph.model_inspector()
        return tuple(
            [g for g in self.plant.GetCollisionGeometriesForBody(f.body())
             if inspector.GetName(g).split("::")[-1] == "pad"]
            for f in self.pads)

    def robot_geometries(self):
        """Every collision GeometryId of both arms (links and pads)."""
        return [g for instance in (self.left_arm, self.right_arm)
                for b in self.plant.GetBodyIndices(instance)
                for g in self.plant.GetCollisionGeometriesForBody(
                    self.plant.get_body(b))]

    def box_geometries(self):
        """The box's collision GeometryIds."""
        return list(self.plant.GetCollisionGeometriesForBody(self.box_body))

    def arm_positions(self, plant_context) -> np.ndarray:
        """[q_l, q_r] from a context of `plant`."""
        return np.concatenate([
            self.plant.GetPositions(plant_context, self.left_arm),
            self.plant.GetPositions(plant_context, self.right_arm)])

    def box_pose(self, plant_context) -> RigidTransform:
        return self.plant.EvalBodyPoseInWorld(plant_context, self.box_body)

    def arm_position_indices(self) -> np.ndarray:
        """(14,): where the robots' positions [q_l, q_r] (the first 14 of
        `robot_state`) sit in the plant's positions."""
        S = _arm_state_selector(self.plant, (self.left_arm, self.right_arm))
        return np.argmax(S[:2 * N_ARM, :self.plant.num_positions()], axis=1)


def _arm_state_selector(plant: MultibodyPlant, arms) -> np.ndarray:
    """The 28 x nx matrix taking the plant's state to [q_l, q_r, v_l, v_r]."""
    joints = [plant.GetJointByName(name, instance).index()
              for instance in arms for name in JOINT_NAMES]
    return plant.MakeStateSelectorMatrix(joints)


def add_world(builder: DiagramBuilder, scenario: Scenario, meshcat=None,
                add_operator: bool = True, add_mocap: bool = True) -> World:
    """Add the scene of `scenario` to `builder` and return its handles.

    Adds the MultibodyPlant (`scenario.plant`, SAP at 1 ms by default) and
    SceneGraph, the two arms at their mounts, the static scenery from
    `world.directives`, the box at `world.box_xyz`, the `place_target`
    frame; the `robot_state` output and `robot_actuation` input; the person
    (`add_operator` and `operator.enabled`: it drives the plant's applied
    spatial force input) and their hands (`world.hands`: geometry for
    Meshcat and the metrics only), the pads' encoder FK and the mocap
    (`add_mocap`);
    and, with a `meshcat`, the visualization (`add_visualization`).

    Nothing is connected to `robot_actuation`: the caller must connect a
    controller (or fix it).  Raises ScenarioError for bad world fields.
    """
    plant, scene_graph = AddMultibodyPlant(scenario.plant, builder)
    plant.set_name("plant")
    # The world's arms: the nominal model, or each arm's perturbed copy.
    scene = add_scene(plant, scene_graph, scenario,
                      arm_urls=world_arm_urls(scenario))
    left, right = scene.left_arm, scene.right_arm
    box, box_body, table = scene.box, scene.box_body, scene.table
    place_target = scene.place_target
    plant.Finalize()

    arms = make_arms_plant(scenario)

    # The arms' true [q_l, q_r, v_l, v_r] out of the plant's state (the
    # ground truth's); robot_state: what the encoders and the velocity
    # estimate make of it (chains/robot.py: the same port when ideal).
    selector = builder.AddNamedSystem(
        "true_robot_state", MatrixGain(_arm_state_selector(plant, (left, right))))
    builder.Connect(plant.get_state_output_port(), selector.get_input_port())
    io = add_robot_io(builder, arms, scenario, selector.get_output_port())
    # robot_actuation: [tau_l, tau_r] through the drives, split to the
    # instances' ports.
    demux = builder.AddNamedSystem("robot_actuation_demux",
                                   Demultiplexer([N_ARM, N_ARM]))
    builder.Connect(io.applied_actuation, demux.get_input_port())
    builder.Connect(demux.get_output_port(0),
                    plant.get_actuation_input_port(left))
    builder.Connect(demux.get_output_port(1),
                    plant.get_actuation_input_port(right))

    world = World(
        plant=plant, scene_graph=scene_graph, arms=arms,
        left_arm=left, right_arm=right, box=box, box_body=box_body,
        table=table,
        left_pad=plant.GetFrameByName("pad_contact", left),
        right_pad=plant.GetFrameByName("pad_contact", right),
        grab_left=plant.GetFrameByName("grab_left", box),
        grab_right=plant.GetFrameByName("grab_right", box),
        marker_left=plant.GetFrameByName("marker_left", box),
        marker_right=plant.GetFrameByName("marker_right", box),
        place_target=place_target,
        robot_state=io.measured_state,
        true_robot_state=selector.get_output_port(),
        robot_actuation=io.actuation,
        robot_io=io,
        box_state=plant.get_state_output_port(box),
        body_poses=plant.get_body_poses_output_port(),
    )
    if add_operator and scenario.operator.enabled:
        world.operator = _add_operator(builder, scenario.operator, plant,
                                       box_body)
        for name in ("hand_position", "holding_force", "released"):
            world.ports[f"operator_{name}"] = world.operator.GetOutputPort(name)
        add_person_hands(builder, world, scenario,
                         world.operator.GetOutputPort("hand_position"),
                         released=world.operator.GetOutputPort("released"))
    if add_mocap:
        # On the measured state: the encoders' noise is already in it.
        fk = add_pad_forward_kinematics(builder, arms.plant, arms.pads)
        builder.Connect(world.robot_state, fk.GetInputPort("robot_state"))
        # [positions; normals] split in C++: one Python calc per FK.
        n = fk.GetOutputPort("pad_positions").size()
        split = builder.AddNamedSystem("pad_fk_split",
                                       Demultiplexer([n, n]))
        builder.Connect(fk.GetOutputPort("pad_fk"), split.get_input_port())
        world.mocap = _add_mocap(builder, scenario.mocap, plant, box_body,
                                [world.grab_left, world.grab_right])
        builder.Connect(split.get_output_port(0),
                        world.mocap.GetInputPort("pad_positions"))
        world.ports["pad_positions"] = split.get_output_port(0)
        world.ports["pad_normals"] = split.get_output_port(1)
        # The mocap's outputs split from its `sample` state port in C++.
        names = ("grab_points", "markers", "valid", "all_valid")
        sizes = [world.mocap.GetOutputPort(name).size() for name in names]
        samples = builder.AddNamedSystem("mocap_split", Demultiplexer(sizes))
        builder.Connect(world.mocap.GetOutputPort("sample"),
                        samples.get_input_port())
        for i, name in enumerate(names):
            world.ports[f"mocap_{name}"] = samples.get_output_port(i)
    if meshcat is not None:
        add_visualization(builder, world, meshcat, scenario)
    return world


# ---------------------------------------------------------------------------
# Meshcat.
# ---------------------------------------------------------------------------

def make_local_meshcat(port: Optional[int] = None):
    """A Meshcat server on localhost only (a free port unless given)."""
    from pydrake.geometry import Meshcat, MeshcatParams
    params = MeshcatParams()
    params.host = "localhost"
    if port is not None:
        params.port = port
    return Meshcat(params)


def start_recording(meshcat, scenario: Scenario, live: bool) -> None:
    """Start recording Meshcat at the visualizer's publish rate; `live`
    also sends each frame to open browsers (False for a headless replay)."""
    meshcat.StartRecording(
        frames_per_second=1.0 / scenario.visualization.publish_period_s,
        set_visualizations_while_recording=live)


def write_replay(meshcat, html: Optional[Path]) -> Optional[Path]:
    """Stop recording, publish the animation (open pages get it as their
    "Animations" controls) and write Meshcat's self-contained
    `StaticHtml()` replay to `html` (None: publish only)."""
    meshcat.StopRecording()
    meshcat.PublishRecording()
    if html is None:
        return None
    html = Path(html)
    html.write_text(meshcat.StaticHtml())
    return html


def add_visualization(builder: DiagramBuilder, world: World, meshcat,
                      scenario: Scenario):
    """MeshcatVisualizer (illustration: the plant's geometry and the
    person's hands, skin-coloured), optionally contact forces, and the
    overlays: true grab points (green), pads (blue), the place target (red
    disc) and, when the mocap is wired, its grab-point estimates (orange,
    grey while occluded).  Returns the MeshcatVisualizer."""
    from pydrake.geometry import (
        MeshcatVisualizer, MeshcatVisualizerParams, Rgba, Role)
    from pydrake.multibody.meshcat import (
        ContactVisualizer, ContactVisualizerParams)
    from drake_handover.systems.meshcat_controls import set_default_camera
    from drake_handover.systems.overlays import (
        EstimatedPoint, MeshcatOverlays, TrackedFrame)

    vis = scenario.visualization
    params = MeshcatVisualizerParams()
    params.publish_period = vis.publish_period_s
    params.role = Role.kIllustration
    params.prefix = "illustration"
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder, world.scene_graph, meshcat, params)
    if vis.show_contacts:
        cparams = ContactVisualizerParams()
        cparams.publish_period = vis.publish_period_s
        cparams.newtons_per_meter = 100.0
        ContactVisualizer.AddToBuilder(builder, world.plant, meshcat, cparams)

    green, blue = Rgba(0.1, 0.8, 0.2, 0.9), Rgba(0.15, 0.35, 0.95, 0.9)
    frames = [TrackedFrame("grab_left", world.grab_left, green),
              TrackedFrame("grab_right", world.grab_right, green),
              TrackedFrame("pad_left", world.left_pad, blue),
              TrackedFrame("pad_right", world.right_pad, blue)]
    context = world.plant.CreateDefaultContext()
    static = [("place_target", world.place_target.CalcPoseInWorld(context),
               Rgba(0.9, 0.1, 0.1, 0.8))]
    estimates = world.ports.get("mocap_grab_points")
    valid = world.ports.get("mocap_valid")
    points = []
    if estimates is not None and valid is not None:
        orange = Rgba(1.0, 0.55, 0.0, 0.95)
        points = [EstimatedPoint("mocap_left", orange),
                  EstimatedPoint("mocap_right", orange)]
    # The person's hands are SceneGraph illustration geometry
    # (systems/person_hands.py), drawn by the visualizer.
    overlays = builder.AddNamedSystem("overlays", MeshcatOverlays(
        meshcat, frames=frames, points=points, static=static,
        publish_period=vis.publish_period_s, radius=vis.overlay_radius))
    builder.Connect(world.body_poses, overlays.GetInputPort("body_poses"))
    set_default_camera(meshcat)
    if points:
        builder.Connect(estimates, overlays.GetInputPort("estimates"))
        builder.Connect(valid, overlays.GetInputPort("valid"))
    world.meshcat = meshcat
    world.visualizer = visualizer
    world.overlays = overlays
    return visualizer


