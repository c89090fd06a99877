"""The simulated arms' truth against the controllers' model: plain
functions behind chains/robot.py.

  perturbed_arm_urdf(text, rng, ...)  a URDF with each link's mass and
      centre of mass drawn around the nominal, and extra joint damping;
  draw_perturbations(seed, arms, ...) one such draw per arm, from the seed;
  coulomb_smoothing(friction, inertia, h)  the velocity scale v_s of
      tau_f = -F_c tanh(v / v_s), the least that keeps the explicit torque
      stable at the plant's step;
  lowpass_coefficient(cutoff_hz, h)   a = exp(-2 pi f_c h) of the velocity
      estimate's first-order low-pass.

Layer: numerics.  Imports the bottom layer only.
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

#: The links whose mass and centre of mass are drawn (link 0 is welded).
LINKS = tuple(f"iiwa_link_{i}" for i in range(1, 8))
JOINTS = tuple(f"iiwa_joint_{i}" for i in range(1, 8))
#: A link's mass factor 1 + e z is kept >= this (e <= 0.3, z clipped).
MIN_MASS_FACTOR = 0.2
#: The draws' z ~ N(0, 1) are clipped to +-this many stds.
CLIP_STDS = 2.5
#: The stream of the scenario seed's draws used for the arms' errors
#: (numpy default_rng([seed, ARM_STREAM])).
ARM_STREAM = 23
#: The smallest Coulomb smoothing velocity, rad/s.
MIN_SMOOTHING = 0.01

ET.register_namespace("drake", "http://drake.mit.edu")


def _xyz(text: str) -> np.ndarray:
    return np.array([float(v) for v in text.split()])


def _text(values) -> str:
    return " ".join(repr(float(v)) for v in values)


def perturbed_arm_urdf(text: str, mass_factors, com_offsets,
                       extra_damping) -> str:
    """The arm URDF `text` with link i's (LINKS) mass and rotational
    inertia times mass_factors[i] (the same shape, another density), its
    centre of mass moved by com_offsets[i] (3, m, in the link frame; the
    inertia about it kept), and joint i's (JOINTS) damping plus
    extra_damping[i] (N m s/rad)."""
    root = ET.fromstring(text)
    links = {link.get("name"): link for link in root.findall("link")}
    joints = {joint.get("name"): joint for joint in root.findall("joint")}
    for name, factor, offset in zip(LINKS, mass_factors, com_offsets):
        inertial = links[name].find("inertial")
        mass = inertial.find("mass")
        mass.set("value", repr(float(mass.get("value")) * float(factor)))
        inertia = inertial.find("inertia")
        for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            inertia.set(key, repr(float(inertia.get(key)) * float(factor)))
        origin = inertial.find("origin")
        origin.set("xyz", _text(_xyz(origin.get("xyz")) + np.asarray(offset)))
    for name, extra in zip(JOINTS, extra_damping):
        dynamics = joints[name].find("dynamics")
        if dynamics is None:
            dynamics = ET.SubElement(joints[name], "dynamics", damping="0")
        dynamics.set("damping",
                     repr(float(dynamics.get("damping", 0.0)) + float(extra)))
    return ET.tostring(root, encoding="unicode")


def draw_errors(seed: int, arms: int, mass_error: float, com_error: float):
    """Per arm, (mass_factors (7), com_offsets (7, 3)): factors 1 + e z and
    offsets s z, z ~ N(0, 1) clipped to +-CLIP_STDS, from
    default_rng([seed, ARM_STREAM]) (the same seed, the same arms)."""
    rng = np.random.default_rng([int(seed), ARM_STREAM])
    out = []
    for _ in range(arms):
        z_mass = np.clip(rng.standard_normal(len(LINKS)), -CLIP_STDS,
                         CLIP_STDS)
        z_com = np.clip(rng.standard_normal((len(LINKS), 3)), -CLIP_STDS,
                        CLIP_STDS)
        factors = np.maximum(1.0 + mass_error * z_mass, MIN_MASS_FACTOR)
        out.append((factors, com_error * z_com))
    return out


def write_model(text: str, suffix: str = ".urdf") -> Path:
    """`text` in a file named by its hash under the temporary directory
    (written once, atomically: parallel runs share it).  Returns its path."""
    folder = Path(tempfile.gettempdir()) / "drake_handover_arms"
    folder.mkdir(parents=True, exist_ok=True)
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()[:24]
    path = folder / f"{digest}{suffix}"
    if not path.is_file():
        tmp = folder / f".{digest}.{os.getpid()}.tmp"
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    return path


def coulomb_smoothing(friction, inertia, h: float) -> np.ndarray:
    """v_s per joint of tau_f = -F_c tanh(v / v_s): near v = 0 it is a
    damping F_c / v_s, applied explicitly (the plant's actuation input is
    held over its step h), stable and not overshooting while h F_c / (v_s
    I) <= 1/2, I the joint's smallest effective inertia.  So v_s =
    max(MIN_SMOOTHING, 2 h F_c / I)."""
    friction = np.asarray(friction, float)
    inertia = np.asarray(inertia, float)
    return np.maximum(MIN_SMOOTHING, 2.0 * h * friction / inertia)


def lowpass_coefficient(cutoff_hz: float, h: float) -> float:
    """a of y_k = a y_{k-1} + (1 - a) u_k: the first-order low-pass at
    cutoff_hz sampled every h (a = exp(-2 pi f_c h))."""
    return math.exp(-2.0 * math.pi * float(cutoff_hz) * float(h))
