"""`HandClearance`: ground truth of the person's hands (systems/
person_hands.py): the least signed distance between any robot geometry and
any hand, from the world SceneGraph's query.

The hands are filtered against everything (the plant's contact never sees
them), so the pairwise queries, which respect filters, skip them;
`QueryObject.ComputeSignedDistancePairClosestPoints` does not, and is asked
for every (hand, robot geometry) pair.  Negative: penetration depth.  Only
the metrics read it (a logger samples it at the hands' period, so its calc
runs once per sample).

Ports
  input   geometry_query (SceneGraph's query output)
  output  clearance (1), m

Layer: systems.
"""

from __future__ import annotations

from pydrake.geometry import QueryObject
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem


class HandClearance(LeafSystem):
    """See the module doc.  hand_ids, robot_ids: GeometryIds (proximity
    role) of the hands and of the robots."""

    def __init__(self, hand_ids, robot_ids):
        super().__init__()
        self._pairs = [(h, r) for h in hand_ids for r in robot_ids]
        if not self._pairs:
            raise ValueError("HandClearance needs at least one hand and one "
                             "robot geometry")
        self._query = self.DeclareAbstractInputPort(
            "geometry_query", AbstractValue.Make(QueryObject()))
        self.DeclareVectorOutputPort("clearance", 1, self._calc)

    def _calc(self, context, output):
        query = self._query.Eval(context)
        distance = query.ComputeSignedDistancePairClosestPoints
        output.SetAtIndex(0, min(distance(h, r).distance
                                 for h, r in self._pairs))
