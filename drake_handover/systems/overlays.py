"""Meshcat overlays: small spheres for points the 3-D model does not show.

Draws, at the visualizer's publish rate:
  * tracked frames of the plant (e.g. the box's true grab points, the pads'
    `pad_contact` frames): a sphere at each frame's origin, from the plant's
    `body_poses` output;
  * estimated points (e.g. the mocap's grab-point estimates) with a validity
    flag per point: a coloured sphere while valid, a grey one while the
    sample is missing/occluded (the last valid position is kept);
  * static markers (e.g. the place target), set once.

While Meshcat is recording (`Meshcat.StartRecording`), every update is also
recorded at the context time, so the `StaticHtml()` replay shows them.

Layer: systems.  No diagram import.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from pydrake.common.value import AbstractValue
from pydrake.geometry import Cylinder, Rgba, Sphere
from pydrake.math import RigidTransform
from pydrake.systems.framework import EventStatus, LeafSystem

GREY = Rgba(0.55, 0.55, 0.55, 0.9)


@dataclass
class TrackedFrame:
    """A frame of the plant drawn as a sphere at its origin."""
    name: str
    frame: object          # a pydrake Frame of the plant
    rgba: Rgba


@dataclass
class EstimatedPoint:
    """A point read from a vector input (3 entries at `offset`)."""
    name: str
    rgba: Rgba


class MeshcatOverlays(LeafSystem):
    """Overlay spheres in Meshcat under `/overlays/...`.

    Ports:
      input body_poses  the plant's body_poses output (when frames are given)
      input estimates   (3k) the estimated points stacked (when points given)
      input valid       (k)  1 where that estimate is valid, 0 where occluded
      input positions   (3m) points always drawn, e.g. the person's hand
                        (when `positions` is given)

    Args:
      meshcat: a pydrake.geometry.Meshcat.
      frames: TrackedFrame list (plant frames).
      points: EstimatedPoint list (vector-input points).
      static: (name, RigidTransform, rgba) list drawn once as flat discs.
      positions: (name, radius, rgba[, offset]) list of always-drawn
        points; the sphere sits `offset` (3, world axes) from the point.
      publish_period: seconds between updates.
      radius: sphere radius, metres.
    """

    def __init__(self, meshcat, frames: Sequence[TrackedFrame] = (),
                 points: Sequence[EstimatedPoint] = (),
                 static: Sequence = (), publish_period: float = 1 / 32,
                 radius: float = 0.015, prefix: str = "/overlays",
                 positions: Sequence = ()):
        super().__init__()
        self._meshcat = meshcat
        self._frames = list(frames)
        self._points = list(points)
        self._positions = [entry[0] for entry in positions]
        self._prefix = prefix
        # Each frame: (path, body index, X_BF).
        self._frame_data = [
            (f"{prefix}/{f.name}", f.frame.body().index(),
             f.frame.GetFixedPoseInBodyFrame()) for f in self._frames]
        if self._frames:
            self.DeclareAbstractInputPort(
                "body_poses", AbstractValue.Make([RigidTransform()]))
        if self._points:
            k = len(self._points)
            self.DeclareVectorInputPort("estimates", 3 * k)
            self.DeclareVectorInputPort("valid", k)
        if self._positions:
            self.DeclareVectorInputPort("positions", 3 * len(self._positions))
        for name, r, rgba, *offset in positions:
            meshcat.SetObject(f"{prefix}/{name}/shape", Sphere(r), rgba)
            if offset:
                meshcat.SetTransform(f"{prefix}/{name}/shape",
                                     RigidTransform(np.asarray(offset[0])))
        for f in self._frames:
            meshcat.SetObject(f"{prefix}/{f.name}", Sphere(radius), f.rgba)
        for p in self._points:
            meshcat.SetObject(f"{prefix}/{p.name}/valid", Sphere(radius),
                              p.rgba)
            meshcat.SetObject(f"{prefix}/{p.name}/occluded", Sphere(radius),
                              GREY)
            meshcat.SetProperty(f"{prefix}/{p.name}/occluded", "visible",
                                False)
        for name, X, rgba in static:
            path = f"{prefix}/{name}"
            meshcat.SetObject(path, Cylinder(2.5 * radius, 0.004), rgba)
            meshcat.SetTransform(path, X)
        self.DeclarePeriodicPublishEvent(publish_period, 0.0, self._publish)
        self.DeclareForcedPublishEvent(self._publish)
        self.DeclareInitializationPublishEvent(self._publish)

    def _publish(self, context):
        t = context.get_time()
        mc = self._meshcat
        if self._frames:
            poses = self.GetInputPort("body_poses").Eval(context)
            for path, body, X_BF in self._frame_data:
                mc.SetTransform(path, poses[int(body)].multiply(X_BF), t)
        if self._positions:
            xyz = self.GetInputPort("positions").Eval(context)
            for i, name in enumerate(self._positions):
                mc.SetTransform(f"{self._prefix}/{name}",
                                RigidTransform(xyz[3 * i:3 * i + 3]), t)
        if self._points:
            est = self.GetInputPort("estimates").Eval(context)
            valid = self.GetInputPort("valid").Eval(context)
            for i, p in enumerate(self._points):
                base = f"{self._prefix}/{p.name}"
                ok = bool(valid[i] > 0.5
                          and np.all(np.isfinite(est[3 * i:3 * i + 3])))
                if ok:
                    mc.SetTransform(base, RigidTransform(est[3 * i:3 * i + 3]),
                                    t)
                mc.SetProperty(f"{base}/valid", "visible", ok, t)
                mc.SetProperty(f"{base}/occluded", "visible", not ok, t)
        return EventStatus.Succeeded()
