"""The controllers' arm model on Pinocchio: M(q), Drake's bias term C(q, v) v,
the gravity torque and the pads' frames (poses, spatial Jacobians, bias
accelerations) in a few compiled calls.

`PinocchioArms(plant, frames)` builds a `pinocchio.Model` from a finalized
Drake `MultibodyPlant` (not from the URDF again: the same bodies, joint
frames, inertias, gravity and reflected rotor inertias the plant holds, so
the two cannot drift apart), with an operational frame for each of
`frames`.  Supported: revolute and weld joints (the arms' model); anything
else raises ValueError.  The generalized coordinates are the plant's, in
the plant's order.

  terms(q, v) -> (M, bias, gravity, J (6k x n), Jdot_v (6k),
                  X (k x 3 x 4))
      M: the mass matrix, reflected inertias on its diagonal (Drake's
      CalcMassMatrix); bias = C(q, v) v (Drake's CalcBiasTerm, no gravity,
      no joint damping: Drake leaves damping out of both); gravity = the
      torque gravity exerts (Drake's CalcGravityGeneralizedForces, the
      negative of Pinocchio's g); for each frame, stacked, Drake's
      CalcJacobianSpatialVelocity (rows [w; v], world) and
      CalcBiasSpatialAcceleration ([alpha; a], world) at its origin, and
      its pose [R | p] in world.  Fresh arrays each call.
  mass_matrix(q) -> M at q alone (the second mass matrix of C^T v).

tests/test_arm_model.py holds it against the Drake plant at 1e-9.

Layer: numerics.  numpy, pinocchio, and pydrake's multibody types to read
the plant.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pydrake.multibody.tree import RevoluteJoint, WeldJoint


def _se3(X) -> "pin.SE3":
    """A Drake RigidTransform as a Pinocchio SE3."""
    return pin.SE3(np.array(X.rotation().matrix()),
                   np.array(X.translation()))


def _joint_model(axis: np.ndarray):
    """Pinocchio's revolute joint about `axis` (unit, in the joint frame):
    the aligned kinds for the coordinate axes."""
    for i, kind in enumerate((pin.JointModelRX, pin.JointModelRY,
                              pin.JointModelRZ)):
        e = np.zeros(3)
        e[i] = 1.0
        if np.array_equal(axis, e):
            return kind()
    return pin.JointModelRevoluteUnaligned(np.asarray(axis, float))


def _inertia(body) -> "pin.Inertia":
    """The body's default spatial inertia (about and in its frame B) as
    Pinocchio's (mass, com, inertia about the com)."""
    M = body.default_spatial_inertia()
    m = M.get_mass()
    c = np.array(M.get_com())
    I_Bo = M.CalcRotationalInertia().CopyToFullMatrix3()
    I_com = I_Bo - m * (c.dot(c) * np.eye(3) - np.outer(c, c))
    return pin.Inertia(m, c, I_com)


def pinocchio_model(plant, frames=()):
    """(pinocchio.Model, frame ids) of the finalized `plant` (see the module
    doc), with one operational frame per Drake frame in `frames`."""
    if not plant.is_finalized():
        raise ValueError("pinocchio_model: the plant must be finalized")
    model = pin.Model()
    model.name = "drake_plant"
    g = np.array(plant.gravity_field().gravity_vector())
    model.gravity = pin.Motion(g, np.zeros(3))
    world = plant.world_body().index()
    # Drake body index -> (pinocchio joint id, pose of the body frame in
    # that joint's frame).
    placed = {world: (0, pin.SE3.Identity())}
    joints = [plant.get_joint(j) for j in plant.GetJointIndices()]
    # The movable joints in the order of their coordinates, so Pinocchio's
    # q is the plant's q; welds wherever their parent is placed.
    joints.sort(key=lambda j: (j.num_positions() == 0, j.position_start()))
    reflected = np.zeros(plant.num_velocities())
    for a in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(a)
        reflected[actuator.joint().velocity_start()] += (
            actuator.default_reflected_inertia())
    pending = list(joints)
    while pending:
        progress = False
        for joint in list(pending):
            parent = joint.parent_body().index()
            if parent not in placed:
                continue
            pending.remove(joint)
            progress = True
            parent_id, X_JP = placed[parent]
            X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame()
            X_CM = joint.frame_on_child().GetFixedPoseInBodyFrame()
            X_MC = _se3(X_CM.inverse())
            child = joint.child_body()
            if isinstance(joint, WeldJoint):
                X_JC = X_JP * _se3(X_PF) * _se3(joint.X_FM()) * X_MC
                if parent_id != 0:
                    model.appendBodyToJoint(parent_id, _inertia(child), X_JC)
                placed[child.index()] = (parent_id, X_JC)
            elif isinstance(joint, RevoluteJoint):
                if model.nq != joint.position_start():
                    raise ValueError("pinocchio_model: the plant's "
                                     "coordinates are not in tree order")
                jid = model.addJoint(
                    parent_id, _joint_model(np.array(joint.revolute_axis())),
                    X_JP * _se3(X_PF), joint.name())
                model.appendBodyToJoint(jid, _inertia(child), X_MC)
                placed[child.index()] = (jid, X_MC)
            else:
                raise ValueError(
                    f"pinocchio_model: joint {joint.name()!r} is a "
                    f"{joint.type_name()}; supported: revolute and weld")
        if not progress:
            raise ValueError("pinocchio_model: bodies not connected to the "
                             "world")
    if model.nv != plant.num_velocities():
        raise ValueError("pinocchio_model: the plant has floating bodies")
    model.armature = reflected
    # Recorded for completeness; neither Drake's terms nor these include
    # the joints' damping (the observers add D v themselves).
    model.damping = np.array([
        j.default_damping() for j in joints if j.num_velocities() == 1])
    ids = []
    for k, frame in enumerate(frames):
        jid, X_JB = placed[frame.body().index()]
        X_BF = _se3(frame.GetFixedPoseInBodyFrame())
        ids.append(model.addFrame(pin.Frame(
            f"frame_{k}_{frame.name()}", jid, X_JB * X_BF,
            pin.FrameType.OP_FRAME)))
    return model, ids


class PinocchioArms:
    """See the module doc."""

    def __init__(self, plant, frames=()):
        self.model, self.frame_ids = pinocchio_model(plant, frames)
        self.n = self.model.nv
        self._data = self.model.createData()
        self._ahead = self.model.createData()
        self._lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def terms(self, q: np.ndarray, v: np.ndarray):
        model, data, lwa = self.model, self._data, self._lwa
        # One pass: M (symmetric), nle = C v - tau_g, g, the joints'
        # placements, velocities, zero-acceleration bias accelerations and
        # Jacobians.
        pin.computeAllTerms(model, data, q, v)
        M = data.M.copy()
        gravity = -data.g
        bias = data.nle + gravity
        k = len(self.frame_ids)
        J = np.empty((6 * k, self.n))
        Jdot_v = np.empty(6 * k)
        X = np.empty((k, 3, 4))
        pin.updateFramePlacements(model, data)
        oMf = data.oMf
        for i, fid in enumerate(self.frame_ids):
            X[i] = oMf[fid].homogeneous[:3]
            # Pinocchio's rows are [v; w], Drake's [w; v].
            Jf = pin.getFrameJacobian(model, data, fid, lwa)
            J[6 * i:6 * i + 3] = Jf[3:]
            J[6 * i + 3:6 * i + 6] = Jf[:3]
            a = pin.getFrameClassicalAcceleration(model, data, fid,
                                                  lwa).vector
            Jdot_v[6 * i:6 * i + 3] = a[3:]
            Jdot_v[6 * i + 3:6 * i + 6] = a[:3]
        return M, bias, gravity, J, Jdot_v, X

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        return pin.crba(self.model, self._ahead, q).copy()
