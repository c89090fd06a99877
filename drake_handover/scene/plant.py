"""The models of the dual-arm scene, built from a scenario.

Conventions (world z up, SI): the arms are model instances `left_arm`
(welded at `world.left_arm`, default y = +0.4) and `right_arm` (y = -0.4),
both facing +x; bodies `iiwa_link_0..7`, joints and actuators
`iiwa_joint_1..7`; frame `pad_contact` on each flange pad (+z the outward
pad normal).  The box is instance/body `box` with frames `grab_left` (+y
face) and `grab_right` (-y face), +z the outward face normal, and mocap
marker frames `marker_left`/`marker_right` `mocap.marker_offset` inside the
box on those normals.  The table (instance `table`) and floor come from the
directives file; `place_target` is a frame on the table top at
`world.place_target_xy`.

Every physical number comes from the scenario: the box (size, mass,
friction, hydroelastic modulus) is rendered as SDF text (`box_sdf`), and the
pads' contact properties are replaced in SceneGraph after parsing
(`RoleAssign.kReplace`), so they can be tuned in YAML.

  make_arms_plant(scenario)     the arms-only plant (controllers' model)
  make_robot_diagram(scenario)  the arms + scenery RobotDiagram (the IK's)
  add_scene(plant, scenario)    arms, scenery, box, place target into a plant

Layer: numerics (the plant and its models).  Imports the bottom layer only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pydrake.geometry import (
    AddCompliantHydroelasticProperties, AddContactMaterial,
    AddRigidHydroelasticProperties, ProximityProperties, RoleAssign,
    SceneGraph)
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import (
    LoadModelDirectives, LoadModelDirectivesFromString, Parser,
    ProcessModelDirectives)
from pydrake.multibody.plant import CoulombFriction, MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, Frame, ModelInstanceIndex
from pydrake.planning import RobotDiagramBuilder

from drake_handover import resources
from drake_handover.scenario import ArmMount, Scenario, ScenarioError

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


def _arms_directives_yaml(scenario: Scenario, arm_urls=None) -> str:
    """Model directives for the two arms, welded at the scenario's mounts,
    with their initial postures as default joint positions.  `arm_urls`:
    {arm name: model URL} replacing world.arm_model per arm (the simulated
    world's perturbed arms, chains/robot.py)."""
    url = resolve_model("world.arm_model", scenario.world.arm_model)
    lines = ["directives:"]
    for name in ARM_NAMES:
        mount: ArmMount = getattr(scenario.world, name)
        lines += [
            "- add_model:",
            f"    name: {name}",
            f"    file: {(arm_urls or {}).get(name, url)}",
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


def add_arms(plant: MultibodyPlant, parser: Parser, scenario: Scenario,
             arm_urls=None):
    text = _arms_directives_yaml(scenario, arm_urls)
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
    left, right = add_arms(plant, parser, scenario)
    plant.Finalize()
    q0 = np.concatenate([scenario.world.left_arm.q0,
                         scenario.world.right_arm.q0]).astype(float)
    return ArmsPlant(plant=plant, left=left, right=right,
                     left_pad=plant.GetFrameByName("pad_contact", left),
                     right_pad=plant.GetFrameByName("pad_contact", right),
                     q0=q0)


#: The pads' contact frames, scoped by arm, in the order [left, right].
PAD_FRAMES = ("left_arm::pad_contact", "right_arm::pad_contact")


def make_robot_diagram(scenario: Scenario, box_obstacle: bool = False):
    """The IK's model: both arms (as in the world) plus the static scenery,
    in a RobotDiagram from a RobotDiagramBuilder (for the
    SceneGraphCollisionChecker), and with `box_obstacle` the box as an
    obstacle (`scene.box_obstacle.add_box_obstacle`).  Its positions are exactly [q_l, q_r].
    Returns (robot_diagram, (left_instance, right_instance))."""
    rdb = RobotDiagramBuilder(time_step=0.0)
    plant, parser = rdb.plant(), rdb.parser()
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    left, right = add_arms(plant, parser, scenario)
    ProcessModelDirectives(
        LoadModelDirectives(directives_path(scenario)), plant,
        parser)
    if box_obstacle:
        from drake_handover.scene.box_obstacle import add_box_obstacle
        add_box_obstacle(plant, scenario)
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
    if w.pad_hydroelastic == "rigid":
        AddRigidHydroelasticProperties(resolution_hint=0.01, properties=props)
    else:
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


def assign_contact_properties(plant: MultibodyPlant, scene_graph: SceneGraph,
                               scenario: Scenario, arms, scenery) -> None:
    """Replace the parsed proximity properties with the scenario's: the pads
    (world.pad_hydroelastic: compliant or rigid hydroelastic, world.pad_*),
    the arm links and the scenery (rigid hydroelastic, world.friction)."""
    inspector = scene_graph.model_inspector()
    source = plant.get_source_id()
    pad_props = _pad_properties(scenario)
    link_props = _rigid_properties(scenario)
    for instance in arms:
        for body_index in plant.GetBodyIndices(instance):
            body = plant.get_body(body_index)
            for gid in plant.GetCollisionGeometriesForBody(body):
                is_pad = inspector.GetName(gid).split("::")[-1] == "pad"
                props = pad_props if is_pad else link_props
                scene_graph.AssignRole(source, gid, props, RoleAssign.kReplace)
    for instance in scenery:
        for body_index in plant.GetBodyIndices(instance):
            body = plant.get_body(body_index)
            for gid in plant.GetCollisionGeometriesForBody(body):
                scene_graph.AssignRole(
                    source, gid, _rigid_properties(scenario),
                    RoleAssign.kReplace)


def directives_path(scenario: Scenario) -> str:
    url = resolve_model("world.directives", scenario.world.directives)
    if url.startswith("package://"):
        return str(MODELS_DIR / url[len("package://drake_handover/"):])
    return url[len("file://"):]


def place_target_offset(scenario: Scenario, directives_path: str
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



@dataclass
class Scene:
    """What `add_scene` added to a plant (not yet finalized)."""
    left_arm: ModelInstanceIndex
    right_arm: ModelInstanceIndex
    box: ModelInstanceIndex
    box_body: object
    table: ModelInstanceIndex
    place_target: Frame


def add_scene(plant: MultibodyPlant, scene_graph: SceneGraph,
              scenario: Scenario, arm_urls=None) -> Scene:
    """Add the arms at their mounts, the scenery of `world.directives`, the
    box at `world.box_xyz` and the `place_target` frame to `plant`, with
    the scenario's contact properties; the caller finalizes.  `arm_urls`:
    per-arm model URLs instead of world.arm_model (add_arms).  Raises
    ScenarioError for bad world fields."""
    parser = make_parser(plant)
    left, right = add_arms(plant, parser, scenario, arm_urls)
    path = directives_path(scenario)
    try:
        ProcessModelDirectives(LoadModelDirectives(path), plant, parser)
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
    assign_contact_properties(plant, scene_graph, scenario, (left, right),
                              scenery)

    # The place target: on the table top's plane at world.place_target_xy.
    table_top = plant.GetFrameByName("table_top", table)
    place_target = plant.AddFrame(FixedOffsetFrame(
        "place_target", table_top, place_target_offset(scenario, path)))
    return Scene(left_arm=left, right_arm=right, box=box, box_body=box_body,
                 table=table, place_target=place_target)
