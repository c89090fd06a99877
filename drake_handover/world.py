"""The dual-arm world: two iiwa14-class arms, a box, a table, from a scenario.

    from drake_handover.world import build_world, make_arms_plant
    builder = DiagramBuilder()
    world = build_world(builder, scenario)          # plant, scene graph, ports
    builder.Connect(my_controller.get_output_port(), world.robot_actuation)
    builder.Connect(world.robot_state, my_controller.get_input_port())

Conventions (COMMON brief): world z up, SI.  The arms are model instances
`left_arm` (welded at `world.left_arm`, default y = +0.4) and `right_arm`
(y = -0.4), both facing +x; bodies `iiwa_link_0..7`, joints and actuators
`iiwa_joint_1..7`; frame `pad_contact` on each flange pad (+z the outward pad
normal).  The box is instance/body `box` with frames `grab_left` (+y face)
and `grab_right` (-y face), +z the outward face normal, and mocap marker
frames `marker_left`/`marker_right` `mocap.marker_offset` inside the box on
those normals.  The table (instance `table`) and floor come from the
directives file; `place_target` is a frame on the table top at
`world.place_target_xy`.

The robots' state everywhere is the arms-only plant's [q_l, q_r, v_l, v_r]
(28) and the actuation [tau_l, tau_r] (14).

Every physical number comes from the scenario: the box (size, mass,
friction, hydroelastic modulus) is rendered as SDF text from it, and the
pads' contact properties are replaced in SceneGraph after parsing
(`RoleAssign.kReplace`), so they can be tuned in YAML.

Layer: diagrams.  Imports systems and the bottom layer only.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

import numpy as np

from pydrake.geometry import (
    AddCompliantHydroelasticProperties, AddContactMaterial,
    AddRigidHydroelasticProperties, ProximityProperties, RoleAssign,
    SceneGraph)
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import (
    LoadModelDirectives, LoadModelDirectivesFromString, Parser,
    ProcessModelDirectives)
from pydrake.multibody.plant import (
    AddMultibodyPlant, CoulombFriction, MultibodyPlant)
from pydrake.multibody.tree import FixedOffsetFrame, Frame, ModelInstanceIndex
from pydrake.planning import RobotDiagramBuilder
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import (
    DiagramBuilder, InputPort, OutputPort)
from pydrake.systems.primitives import Demultiplexer, MatrixGain, PassThrough

from drake_handover import resources
from drake_handover.results import ProgressLine, RunOptions
from drake_handover.scenario import ArmMount, Scenario, ScenarioError
from drake_handover.systems.gravity_hold import GravityHold
from drake_handover.systems.mocap import add_mocap as _add_mocap
from drake_handover.systems.operator import add_operator as _add_operator
from drake_handover.systems.pad_kinematics import add_pad_forward_kinematics

#: The folder of our models, registered as package `drake_handover`.
MODELS_DIR = resources.models_dir()
PACKAGE_XML = resources.package_xml()

ARM_NAMES = ("left_arm", "right_arm")
N_ARM = 7
JOINT_NAMES = tuple(f"iiwa_joint_{i}" for i in range(1, N_ARM + 1))


# ---------------------------------------------------------------------------
# Parsing helpers.
# ---------------------------------------------------------------------------

def make_parser(plant: MultibodyPlant) -> Parser:
    """A Parser for `plant` that knows `package://drake_handover`."""
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    return parser


def resolve_model(path: str, value: str) -> str:
    """A scenario model reference as a URL Drake can parse.

    `value` is a `package://drake_handover/...` URL or a path relative to
    models/ (or absolute).  Raises ScenarioError naming `path` when the file
    does not exist."""
    prefix = "package://drake_handover/"
    if value.startswith("package://"):
        if not value.startswith(prefix):
            raise ScenarioError(
                f"{path} = {value!r} names an unknown package; allowed: "
                f"{prefix}... or a path under {MODELS_DIR}")
        file = MODELS_DIR / value[len(prefix):]
        url = value
    else:
        file = Path(value)
        if not file.is_absolute():
            file = MODELS_DIR / file
        url = "file://" + str(file.resolve())
    if not file.is_file():
        raise ScenarioError(
            f"{path} = {value!r}: no such model file ({file}); allowed: "
            f"a file under {MODELS_DIR}, e.g. {prefix}iiwa14/iiwa14.urdf")
    return url


def _arms_directives_yaml(scenario: Scenario) -> str:
    """Model directives for the two arms, welded at the scenario's mounts,
    with their initial postures as default joint positions."""
    url = resolve_model("world.arm_model", scenario.world.arm_model)
    lines = ["directives:"]
    for name in ARM_NAMES:
        mount: ArmMount = getattr(scenario.world, name)
        lines += [
            "- add_model:",
            f"    name: {name}",
            f"    file: {url}",
            "    default_joint_positions:",
        ]
        for joint, q in zip(JOINT_NAMES, mount.q0):
            lines.append(f"      {joint}: [{float(q)!r}]")
        lines += [
            "- add_weld:",
            "    parent: world",
            f"    child: {name}::iiwa_link_0",
            "    X_PC:",
            f"      translation: [{', '.join(repr(float(v)) for v in mount.xyz)}]",
            f"      rotation: !Rpy {{ deg: [{', '.join(repr(float(v)) for v in mount.rpy_deg)}] }}",
        ]
    return "\n".join(lines) + "\n"


def _add_arms(plant: MultibodyPlant, parser: Parser, scenario: Scenario):
    text = _arms_directives_yaml(scenario)
    try:
        directives = LoadModelDirectivesFromString(text)
        ProcessModelDirectives(directives, plant, parser)
    except RuntimeError as e:
        raise ScenarioError(
            f"world.arm_model = {scenario.world.arm_model!r} could not be "
            f"loaded: {' '.join(str(e).split())}") from None
    left = plant.GetModelInstanceByName("left_arm")
    right = plant.GetModelInstanceByName("right_arm")
    for name, instance in zip(ARM_NAMES, (left, right)):
        missing = [j for j in JOINT_NAMES
                   if not (plant.HasJointNamed(j, instance)
                           and plant.HasJointActuatorNamed(j, instance))]
        if missing:
            raise ScenarioError(
                f"world.arm_model = {scenario.world.arm_model!r} lacks the "
                f"actuated joints {missing}; allowed: a 7-joint arm with "
                "joints and actuators iiwa_joint_1..iiwa_joint_7")
        if not plant.HasFrameNamed("pad_contact", instance):
            raise ScenarioError(
                f"world.arm_model = {scenario.world.arm_model!r} has no frame "
                "'pad_contact'; allowed: an arm model with a pad_contact frame")
        q0 = getattr(scenario.world, name).q0
        for i, joint_name in enumerate(JOINT_NAMES):
            joint = plant.GetJointByName(joint_name, instance)
            lo, hi = joint.position_lower_limits()[0], joint.position_upper_limits()[0]
            if not lo <= q0[i] <= hi:
                raise ScenarioError(
                    f"world.{name}.q0[{i}] = {q0[i]!r} is out of range; "
                    f"allowed: [{lo:g}, {hi:g}] ({joint_name}'s limits)")
    return left, right


# ---------------------------------------------------------------------------
# The arms-only plant (for controllers' own contexts).
# ---------------------------------------------------------------------------

@dataclass
class ArmsPlant:
    """A finalized MultibodyPlant of just the two welded arms.

    State [q_l(7), q_r(7), v_l(7), v_r(7)], actuation [tau_l(7), tau_r(7)];
    the default context holds the scenario's initial postures.  Continuous
    (time_step 0): controllers use it for M(q), C(q, v), tau_g(q), Jacobians.
    """
    plant: MultibodyPlant
    # Model instance of the arm on +y.
    left: ModelInstanceIndex
    # Model instance of the arm on -y.
    right: ModelInstanceIndex
    # The pads' `pad_contact` frames (+z the outward pad normal).
    left_pad: Frame
    right_pad: Frame
    # The initial (held) posture [q_l, q_r] (14).
    q0: np.ndarray

    @property
    def instances(self):
        return (self.left, self.right)

    @property
    def pads(self):
        return (self.left_pad, self.right_pad)


def make_arms_plant(scenario: Scenario, time_step: float = 0.0) -> ArmsPlant:
    """The two arms of `scenario` (welded at its mounts) and nothing else.

    No box, table or SceneGraph: a controller's own model of the robots.
    Raises ScenarioError for a missing/bad arm model or q0 out of limits."""
    plant = MultibodyPlant(time_step)
    parser = make_parser(plant)
    left, right = _add_arms(plant, parser, scenario)
    plant.Finalize()
    q0 = np.concatenate([scenario.world.left_arm.q0,
                         scenario.world.right_arm.q0]).astype(float)
    return ArmsPlant(plant=plant, left=left, right=right,
                     left_pad=plant.GetFrameByName("pad_contact", left),
                     right_pad=plant.GetFrameByName("pad_contact", right),
                     q0=q0)


#: The pads' contact frames, scoped by arm, in the order [left, right].
PAD_FRAMES = ("left_arm::pad_contact", "right_arm::pad_contact")


def make_robot_diagram(scenario: Scenario):
    """The IK's model: both arms (as in the world) plus the static scenery,
    in a RobotDiagram from a RobotDiagramBuilder (for the
    SceneGraphCollisionChecker).  Its positions are exactly [q_l, q_r].
    Returns (robot_diagram, (left_instance, right_instance))."""
    rdb = RobotDiagramBuilder(time_step=0.0)
    plant, parser = rdb.plant(), rdb.parser()
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    left, right = _add_arms(plant, parser, scenario)
    ProcessModelDirectives(
        LoadModelDirectives(_directives_path(scenario)), plant,
        parser)
    plant.Finalize()
    assert plant.num_positions() == 14, "the IK model must hold only the arms"
    return rdb.Build(), (left, right)



# ---------------------------------------------------------------------------
# The box, rendered from the scenario.
# ---------------------------------------------------------------------------

def box_sdf(scenario: Scenario) -> str:
    """The box model as SDF text: size, mass, friction, hydroelastic modulus
    and the grab/marker frames, all from the scenario."""
    w = scenario.world
    sx, sy, sz = (float(v) for v in w.box_size)
    m = float(w.box_mass)
    ixx = m / 12.0 * (sy**2 + sz**2)
    iyy = m / 12.0 * (sx**2 + sz**2)
    izz = m / 12.0 * (sx**2 + sy**2)
    off = float(scenario.mocap.marker_offset)
    if off >= sy / 2:
        raise ScenarioError(
            f"mocap.marker_offset = {off!r} is out of range; allowed: "
            f"[0, {sy / 2:g}) (inside the box, half of world.box_size[1])")
    mu = float(w.box_friction)
    relax = ("" if w.relaxation_time is None else
             f"<drake:relaxation_time>{w.relaxation_time!r}"
             "</drake:relaxation_time>")
    half_pi = math.pi / 2
    return f"""<?xml version="1.0"?>
<sdf version="1.9" xmlns:drake="http://drake.mit.edu">
  <model name="box">
    <link name="box">
      <inertial>
        <mass>{m!r}</mass>
        <inertia>
          <ixx>{ixx!r}</ixx><iyy>{iyy!r}</iyy><izz>{izz!r}</izz>
          <ixy>0</ixy><ixz>0</ixz><iyz>0</iyz>
        </inertia>
      </inertial>
      <visual name="visual">
        <geometry><box><size>{sx!r} {sy!r} {sz!r}</size></box></geometry>
        <material><diffuse>0.78 0.6 0.38 1</diffuse></material>
      </visual>
      <collision name="collision">
        <geometry><box><size>{sx!r} {sy!r} {sz!r}</size></box></geometry>
        <drake:proximity_properties>
          <drake:compliant_hydroelastic/>
          <drake:hydroelastic_modulus>{float(w.box_hydroelastic_modulus)!r}</drake:hydroelastic_modulus>
          <drake:mesh_resolution_hint>0.05</drake:mesh_resolution_hint>
          <drake:hunt_crossley_dissipation>{float(w.hunt_crossley_dissipation)!r}</drake:hunt_crossley_dissipation>
          <drake:point_contact_stiffness>{float(w.point_stiffness)!r}</drake:point_contact_stiffness>
          {relax}
          <drake:mu_dynamic>{mu!r}</drake:mu_dynamic>
          <drake:mu_static>{mu!r}</drake:mu_static>
        </drake:proximity_properties>
      </collision>
    </link>
    <frame name="grab_left" attached_to="box">
      <pose>0 {sy / 2!r} 0 {-half_pi!r} 0 0</pose>
    </frame>
    <frame name="grab_right" attached_to="box">
      <pose>0 {-sy / 2!r} 0 {half_pi!r} 0 0</pose>
    </frame>
    <frame name="marker_left" attached_to="box">
      <pose>0 {sy / 2 - off!r} 0 {-half_pi!r} 0 0</pose>
    </frame>
    <frame name="marker_right" attached_to="box">
      <pose>0 {-(sy / 2 - off)!r} 0 {half_pi!r} 0 0</pose>
    </frame>
  </model>
</sdf>
"""


# ---------------------------------------------------------------------------
# Contact properties from the scenario.
# ---------------------------------------------------------------------------

def _pad_properties(scenario: Scenario) -> ProximityProperties:
    w = scenario.world
    props = ProximityProperties()
    AddContactMaterial(dissipation=float(w.hunt_crossley_dissipation),
                       point_stiffness=float(w.point_stiffness),
                       friction=CoulombFriction(w.pad_friction, w.pad_friction),
                       properties=props)
    AddCompliantHydroelasticProperties(
        resolution_hint=0.01,
        hydroelastic_modulus=float(w.pad_hydroelastic_modulus),
        properties=props)
    if w.relaxation_time is not None:
        props.AddProperty("material", "relaxation_time",
                          float(w.relaxation_time))
    return props


def _rigid_properties(scenario: Scenario) -> ProximityProperties:
    """world.friction, rigid hydroelastic: the compliant box and pads meet
    these surfaces with hydroelastic contact; two rigid surfaces (arm on
    arm, arm on table) fall back to point contact under
    `hydroelastic_with_fallback` (strict `hydroelastic` rejects such pairs
    once their bounding boxes overlap: a Drake limitation)."""
    mu = float(scenario.world.friction)
    props = ProximityProperties()
    AddContactMaterial(friction=CoulombFriction(mu, mu), properties=props)
    # The resolution hint tessellates rigid cylinders and spheres (2 cm).
    AddRigidHydroelasticProperties(resolution_hint=0.02, properties=props)
    return props


def _assign_contact_properties(plant: MultibodyPlant, scene_graph: SceneGraph,
                               scenario: Scenario, arms, scenery) -> None:
    """Replace the parsed proximity properties with the scenario's: the pads
    (compliant hydroelastic, world.pad_*), the arm links and the scenery
    (rigid hydroelastic, world.friction)."""
    inspector = scene_graph.model_inspector()
    source = plant.get_source_id()
    pad_props = _pad_properties(scenario)
    for instance in arms:
        for body_index in plant.GetBodyIndices(instance):
            body = plant.get_body(body_index)
            for gid in plant.GetCollisionGeometriesForBody(body):
                is_pad = inspector.GetName(gid).split("::")[-1] == "pad"
                props = pad_props if is_pad else _rigid_properties(scenario)
                scene_graph.AssignRole(source, gid, props, RoleAssign.kReplace)
    for instance in scenery:
        for body_index in plant.GetBodyIndices(instance):
            body = plant.get_body(body_index)
            for gid in plant.GetCollisionGeometriesForBody(body):
                scene_graph.AssignRole(
                    source, gid, _rigid_properties(scenario),
                    RoleAssign.kReplace)


# ---------------------------------------------------------------------------
# The world diagram.
# ---------------------------------------------------------------------------

@dataclass
class World:
    """What `build_world` added, for controllers and diagrams to wire.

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
    # Output: the robots' state [q_l, q_r, v_l, v_r] (28).
    robot_state: OutputPort
    # Input: the robots' actuation [tau_l, tau_r] (14).
    robot_actuation: InputPort
    # Output: the box's free-body state [quat wxyz, p, w, v] (13).
    box_state: OutputPort
    # Output: every body's pose (the plant's body_poses port).
    body_poses: OutputPort
    # The simulated person and the mocap, when the scenario enables them
    # and their systems exist (else None).
    operator: Any = None
    mocap: Any = None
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


def _arm_state_selector(plant: MultibodyPlant, arms) -> np.ndarray:
    """The 28 x nx matrix taking the plant's state to [q_l, q_r, v_l, v_r]."""
    joints = [plant.GetJointByName(name, instance).index()
              for instance in arms for name in JOINT_NAMES]
    return plant.MakeStateSelectorMatrix(joints)


def build_world(builder: DiagramBuilder, scenario: Scenario, meshcat=None,
                add_operator: bool = True, add_mocap: bool = True) -> World:
    """Add the scene of `scenario` to `builder` and return its handles.

    Adds the MultibodyPlant (`scenario.plant`, SAP at 1 ms by default) and
    SceneGraph, the two arms at their mounts, the static scenery from
    `world.directives`, the box at `world.box_xyz`, the `place_target`
    frame; the `robot_state` output and `robot_actuation` input; the person
    (`add_operator` and `operator.enabled`: it drives the plant's applied
    spatial force input), the pads' encoder FK and the mocap (`add_mocap`);
    and, with a `meshcat`, the visualization (`add_visualization`).

    Nothing is connected to `robot_actuation`: the caller must connect a
    controller (or fix it).  Raises ScenarioError for bad world fields.
    """
    plant, scene_graph = AddMultibodyPlant(scenario.plant, builder)
    plant.set_name("plant")
    parser = make_parser(plant)
    left, right = _add_arms(plant, parser, scenario)

    directives_path = _directives_path(scenario)
    try:
        ProcessModelDirectives(LoadModelDirectives(directives_path), plant,
                               parser)
    except RuntimeError as e:
        raise ScenarioError(
            f"world.directives = {scenario.world.directives!r} could not be "
            f"loaded: {' '.join(str(e).split())}") from None
    if not plant.HasModelInstanceNamed("table"):
        raise ScenarioError(
            f"world.directives = {scenario.world.directives!r} adds no model "
            "named 'table'; allowed: directives with a 'table' model that "
            "has a 'table_top' frame")
    table = plant.GetModelInstanceByName("table")
    if not plant.HasFrameNamed("table_top", table):
        raise ScenarioError(
            f"world.directives = {scenario.world.directives!r}: the table has "
            "no 'table_top' frame; allowed: a table model with a table_top "
            "frame")

    box = parser.AddModelsFromString(box_sdf(scenario), "sdf")[0]
    box_body = plant.GetBodyByName("box", box)
    plant.SetDefaultFloatingBaseBodyPose(
        box_body, RigidTransform(np.asarray(scenario.world.box_xyz, float)))

    scenery = [i for i in (plant.GetModelInstanceByName(n)
                           for n in ("table", "floor")
                           if plant.HasModelInstanceNamed(n))]
    _assign_contact_properties(plant, scene_graph, scenario, (left, right),
                               scenery)

    # The place target: on the table top's plane at world.place_target_xy.
    table_top = plant.GetFrameByName("table_top", table)
    X_TP = _place_target_offset(scenario, directives_path)
    place_target = plant.AddFrame(
        FixedOffsetFrame("place_target", table_top, X_TP))
    plant.Finalize()

    arms = make_arms_plant(scenario)

    # robot_state: the arms' [q_l, q_r, v_l, v_r] out of the plant's state.
    selector = builder.AddNamedSystem(
        "robot_state", MatrixGain(_arm_state_selector(plant, (left, right))))
    builder.Connect(plant.get_state_output_port(), selector.get_input_port())
    # robot_actuation: [tau_l, tau_r] split to the instances' ports.
    actuation = builder.AddNamedSystem("robot_actuation", PassThrough(2 * N_ARM))
    demux = builder.AddNamedSystem("robot_actuation_demux",
                                   Demultiplexer([N_ARM, N_ARM]))
    builder.Connect(actuation.get_output_port(), demux.get_input_port())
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
        robot_state=selector.get_output_port(),
        robot_actuation=actuation.get_input_port(),
        box_state=plant.get_state_output_port(box),
        body_poses=plant.get_body_poses_output_port(),
    )
    if add_operator and scenario.operator.enabled:
        world.operator = _add_operator(builder, scenario.operator, plant,
                                       box_body)
        for name in ("hand_position", "holding_force", "released"):
            world.ports[f"operator_{name}"] = world.operator.GetOutputPort(name)
    if add_mocap:
        fk = add_pad_forward_kinematics(
            builder, arms.plant, arms.pads,
            encoder_noise_std=scenario.mocap.encoder_noise_std,
            period=scenario.plant.time_step or 0.001)
        builder.Connect(world.robot_state, fk.GetInputPort("robot_state"))
        world.mocap = _add_mocap(builder, scenario.mocap, plant, box_body,
                                [world.grab_left, world.grab_right])
        builder.Connect(fk.GetOutputPort("pad_positions"),
                        world.mocap.GetInputPort("pad_positions"))
        world.ports["pad_positions"] = fk.GetOutputPort("pad_positions")
        world.ports["pad_normals"] = fk.GetOutputPort("pad_normals")
        for name in ("grab_points", "markers", "valid", "all_valid"):
            world.ports[f"mocap_{name}"] = world.mocap.GetOutputPort(name)
    if meshcat is not None:
        add_visualization(builder, world, meshcat, scenario)
    return world


def _directives_path(scenario: Scenario) -> str:
    url = resolve_model("world.directives", scenario.world.directives)
    if url.startswith("package://"):
        return str(MODELS_DIR / url[len("package://drake_handover/"):])
    return url[len("file://"):]


def _place_target_offset(scenario: Scenario, directives_path: str
                         ) -> RigidTransform:
    """X_TP: the place target in the table_top frame, at world x, y =
    world.place_target_xy on the top's plane.  Parses the scenery alone
    (a throw-away plant) to read the welded table top's pose and extent;
    raises ScenarioError when the target is off the table top."""
    plant = MultibodyPlant(0.0)
    scene_graph = SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    ProcessModelDirectives(LoadModelDirectives(directives_path), plant,
                           make_parser(plant))
    plant.Finalize()
    context = plant.CreateDefaultContext()
    table = plant.GetModelInstanceByName("table")
    X_WT = plant.GetFrameByName("table_top", table).CalcPoseInWorld(context)
    xy = [float(v) for v in scenario.world.place_target_xy]
    # The point of the top's plane (z_T = 0) above/below world (x, y).
    R = X_WT.rotation().matrix()
    n, p0 = R[:, 2], X_WT.translation()
    if abs(n[2]) < 1e-6:
        raise ScenarioError(
            f"world.directives = {scenario.world.directives!r}: the table "
            "top is vertical; allowed: a table whose table_top +z points up")
    z = p0[2] - (n[0] * (xy[0] - p0[0]) + n[1] * (xy[1] - p0[1])) / n[2]
    p_TP = X_WT.inverse().multiply(np.array([xy[0], xy[1], z]))
    inspector = scene_graph.model_inspector()
    extents = []
    for body_index in plant.GetBodyIndices(table):
        body = plant.get_body(body_index)
        X_WB = plant.EvalBodyPoseInWorld(context, body)
        for gid in plant.GetCollisionGeometriesForBody(body):
            shape = inspector.GetShape(gid)
            if type(shape).__name__ != "Box":
                continue
            X_WG = X_WB.multiply(inspector.GetPoseInFrame(gid))
            p_G = X_WG.inverse().multiply(np.array([xy[0], xy[1], z]))
            half = np.array([shape.width(), shape.depth()]) / 2
            if np.all(np.abs(p_G[:2]) <= half + 1e-9):
                return RigidTransform(p_TP)
            c = X_WG.translation()
            extents.append(f"x in [{c[0] - half[0]:g}, {c[0] + half[0]:g}], "
                           f"y in [{c[1] - half[1]:g}, {c[1] + half[1]:g}]")
    raise ScenarioError(
        f"world.place_target_xy = {xy} is off the table top; allowed: "
        + ("; ".join(extents) or "a point over the table's collision box"))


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


def write_replay(meshcat, html: Path) -> Path:
    """Stop recording, publish the animation and write Meshcat's
    self-contained `StaticHtml()` replay to `html`."""
    meshcat.StopRecording()
    meshcat.PublishRecording()
    html = Path(html)
    html.write_text(meshcat.StaticHtml())
    return html


def add_visualization(builder: DiagramBuilder, world: World, meshcat,
                      scenario: Scenario):
    """MeshcatVisualizer (illustration), optionally contact forces, and the
    overlays: true grab points (green), pads (blue), the place target (red
    disc), the person's hand (skin-coloured, when the person is wired) and,
    when the mocap is wired, its grab-point estimates (orange, grey while
    occluded).  Returns the MeshcatVisualizer."""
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
    hand = world.ports.get("operator_hand_position")
    positions = []
    if hand is not None:
        # The hand is the target of the box's centre; draw it on the box's
        # person-side (+x) face, where a carrying hand would be.
        reach = 0.5 * float(scenario.world.box_size[0]) + 0.045
        positions = [("hand", 0.05, Rgba(0.93, 0.75, 0.6, 0.9),
                      [reach, 0.0, 0.0])]
    overlays = builder.AddNamedSystem("overlays", MeshcatOverlays(
        meshcat, frames=frames, points=points, static=static,
        publish_period=vis.publish_period_s, radius=vis.overlay_radius,
        positions=positions))
    builder.Connect(world.body_poses, overlays.GetInputPort("body_poses"))
    if positions:
        builder.Connect(hand, overlays.GetInputPort("positions"))
    set_default_camera(meshcat)
    if points:
        builder.Connect(estimates, overlays.GetInputPort("estimates"))
        builder.Connect(valid, overlays.GetInputPort("valid"))
    world.meshcat = meshcat
    world.visualizer = visualizer
    world.overlays = overlays
    return visualizer


# ---------------------------------------------------------------------------
# The `world` job.
# ---------------------------------------------------------------------------

def build_world_job(scenario: Scenario, meshcat=None):
    """The `world` job's diagram: the world with both arms held at their q0
    by `GravityHold` (gravity compensation + joint PD, world.hold_*).
    Returns (diagram, world)."""
    builder = DiagramBuilder()
    world = build_world(builder, scenario, meshcat=meshcat)
    hold = builder.AddNamedSystem("gravity_hold", GravityHold(
        world.arms.plant, world.arms.q0,
        kp=scenario.world.hold_stiffness, kd=scenario.world.hold_damping))
    builder.Connect(world.robot_state, hold.get_input_port())
    builder.Connect(hold.get_output_port(), world.robot_actuation)
    diagram = builder.Build()
    diagram.set_name("world")
    return diagram, world


def run(scenario: Scenario, options: RunOptions) -> dict:
    """Kind `world`: the arms hold their posture while the person (if
    enabled) carries the box in.  Headless and as fast as possible unless a
    live Meshcat is given (then at visualization.realtime_rate).  With
    options.html, records and writes Meshcat's self-contained replay."""
    from pydrake.common import RandomGenerator

    meshcat = options.meshcat
    if meshcat is None and options.html is not None:
        meshcat = make_local_meshcat()
    diagram, world = build_world_job(scenario, meshcat)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    diagram.SetRandomContext(context, RandomGenerator(scenario.seed))
    if options.meshcat is not None:
        simulator.set_target_realtime_rate(
            scenario.visualization.realtime_rate)
    plant_context = world.plant.GetMyContextFromRoot(context)
    if meshcat is not None and options.html is not None:
        start_recording(meshcat, scenario, live=options.meshcat is not None)
    simulator.Initialize()

    q_start = world.arm_positions(plant_context)
    progress = ProgressLine(scenario.duration_s, "world",
                            enabled=options.progress)
    drift = 0.0
    box_min_z = world.box_pose(plant_context).translation()[2]
    mocap_checks, mocap_valid, mocap_errors = 0, 0, []
    steps = max(1, int(math.ceil(scenario.duration_s / 0.05)))
    wall0 = time.perf_counter()
    for k in range(1, steps + 1):
        t = min(scenario.duration_s, k * scenario.duration_s / steps)
        simulator.AdvanceTo(t)
        q = world.arm_positions(plant_context)
        drift = max(drift, float(np.max(np.abs(q - world.arms.q0))))
        box_min_z = min(box_min_z,
                        float(world.box_pose(plant_context).translation()[2]))
        if world.mocap is not None:
            # The latest mocap sample against the true grab points now.
            mocap_context = world.mocap.GetMyContextFromRoot(context)
            grab = np.asarray(world.ports["mocap_grab_points"].Eval(
                mocap_context)).reshape(2, 3)
            valid = np.asarray(world.ports["mocap_valid"].Eval(mocap_context))
            for i, frame in enumerate(world.grabs):
                mocap_checks += 1
                if valid[i] > 0.5:
                    mocap_valid += 1
                    true = frame.CalcPoseInWorld(plant_context).translation()
                    mocap_errors.append(float(np.linalg.norm(grab[i] - true)))
        progress.update(t)
    wall = time.perf_counter() - wall0
    progress.done()

    if meshcat is not None and options.html is not None:
        write_replay(meshcat, options.html)

    X_WB = world.box_pose(plant_context)
    v_box = world.plant.EvalBodySpatialVelocityInWorld(
        plant_context, world.box_body)
    metrics = {
        "sim_time_s": float(scenario.duration_s),
        "wall_time_s": wall,
        "real_time_factor": scenario.duration_s / wall if wall > 0 else None,
        "time_step_s": float(scenario.plant.time_step),
        "contact_model": scenario.plant.contact_model,
        "arm_posture_drift_max_rad": drift,
        "arm_start_error_rad": float(np.max(np.abs(q_start - world.arms.q0))),
        "box_final_xyz": X_WB.translation().tolist(),
        "box_final_speed_mps": float(np.linalg.norm(v_box.translational())),
        "box_min_z_m": box_min_z,
    }
    if world.mocap is not None and mocap_checks:
        # Checked every 0.05 s: the valid fraction and the grab-point error
        # (noise plus up to one sample period of motion, 1/rate_hz).
        metrics["mocap_valid_fraction"] = mocap_valid / mocap_checks
        metrics["mocap_grab_error_median_mm"] = (
            1e3 * float(np.median(mocap_errors)) if mocap_errors else None)
    if world.operator is not None:
        op_context = world.operator.GetMyContextFromRoot(context)
        hand = world.operator.GetOutputPort("hand_position").Eval(op_context)
        metrics["hand_final_xyz"] = np.asarray(hand).tolist()
        metrics["box_to_hand_m"] = float(
            np.linalg.norm(X_WB.translation() - hand))
        metrics["operator_released"] = bool(
            world.operator.GetOutputPort("released").Eval(op_context)[0] > 0.5)
    if options.html is not None:
        metrics["html"] = str(options.html)
    return metrics
