"""`HandClearance`: ground truth of the person's hands (systems/
person_hands.py): the least signed distance between any robot geometry and
any hand, from the world SceneGraph's query.

The hands are filtered against everything (the plant's contact never sees
them), so the pairwise queries, which respect filters, skip them;
`QueryObject.ComputeSignedDistancePairClosestPoints` does not, and is asked
for the pairs that can be nearest: each geometry's bounding sphere about
its frame (from the SceneGraph inspector's shape) bounds each pair's
distance from below, |c_h - c_r| - R_h - R_r; pairs are solved exactly in
the order of their bounds until the next bound exceeds the least distance
found, so the output is the exact least distance over all pairs (a shape
without a bounding radius here is always solved).  Negative: penetration
depth.  Only the metrics read it (a logger samples it at the hands' period,
so its calc runs once per sample).

Ports
  input   geometry_query (SceneGraph's query output)
  output  clearance (1), m

Layer: systems.
"""

from __future__ import annotations

import math

import numpy as np

from pydrake.common.value import AbstractValue
from pydrake.geometry import (Box, Capsule, Cylinder, Ellipsoid, QueryObject,
                              Sphere)
from pydrake.systems.framework import LeafSystem


def bounding_radius(shape) -> float:
    """The radius of a sphere about the shape's frame origin that holds the
    shape (inf where unknown: the pair is always solved exactly)."""
    if isinstance(shape, Sphere):
        return shape.radius()
    if isinstance(shape, Box):
        return 0.5 * math.sqrt(shape.width() ** 2 + shape.depth() ** 2
                               + shape.height() ** 2)
    if isinstance(shape, Cylinder):
        return math.hypot(shape.radius(), 0.5 * shape.length())
    if isinstance(shape, Capsule):
        return shape.radius() + 0.5 * shape.length()
    if isinstance(shape, Ellipsoid):
        return max(shape.a(), shape.b(), shape.c())
    return math.inf


class HandClearance(LeafSystem):
    """See the module doc.  hand_ids, robot_ids: GeometryIds (proximity
    role) of the hands and of the robots; inspector: the SceneGraph's
    model inspector (the shapes' bounding radii)."""

    def __init__(self, hand_ids, robot_ids, inspector):
        super().__init__()
        self._hands, self._robots = list(hand_ids), list(robot_ids)
        if not self._hands or not self._robots:
            raise ValueError("HandClearance needs at least one hand and one "
                             "robot geometry")
        self._ids = self._hands + self._robots
        self._n = n = len(self._hands)
        radius = [bounding_radius(inspector.GetShape(g)) for g in self._ids]
        # R_h + R_r per pair, (hands, robots), and the pairs in that
        # (row-major) order.
        self._radii = np.add.outer(radius[:n], radius[n:])
        self._pairs = [(h, r) for h in self._hands for r in self._robots]
        self._query = self.DeclareAbstractInputPort(
            "geometry_query", AbstractValue.Make(QueryObject()))
        self.DeclareVectorOutputPort("clearance", 1, self._calc)

    def _calc(self, context, output):
        query = self._query.Eval(context)
        centre = np.array([query.GetPoseInWorld(g).translation()
                           for g in self._ids])
        n = self._n
        gap = centre[:n, None, :] - centre[None, n:, :]
        bound = (np.sqrt(np.einsum("ijk,ijk->ij", gap, gap))
                 - self._radii).ravel()
        distance = query.ComputeSignedDistancePairClosestPoints
        best = math.inf
        for k in np.argsort(bound).tolist():
            if bound[k] >= best:
                break
            best = min(best, distance(*self._pairs[k]).distance)
        output.SetAtIndex(0, best)
