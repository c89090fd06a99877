"""`PadConfidenceEstimator`: eq. (8) per pad, combined for eq. (9).

The 6-D criterion (both pads stacked against both grab points) cannot tell
which pad is still open: its P can pass delta_p while one pad is in contact
and the other 5 mm off.  Here each pad i has its own criterion: its own
window (a `windows.ScalarWindow`, or the trend model's window), its own
validity (the mocap's per-marker ``valid``) and its own P_i, on one of two
contact distances (`distance`):

* ``point`` (d = 3): the relative vector r_i = pad_i - grab_i;
* ``normal_gap`` (d = 1): the signed gap of the pad's surface to its
  grab face's plane, g_i = n_i . (pad_i - grab_i) + a sqrt(1 - (n_i .
  z_i)^2) (`normal_gaps`): n_i the face normal into the box from the
  mocap's grab axis (`face_normals`; the pads' FK normals z_i, time-aligned
  like the positions, sign it and stand in when a grab point is missing),
  a = `pad_radius` (the pad as a disc: a pad tilted against the face
  touches it with its rim), so g_i = -standoff at the standoff and ~0 on
  the face.  A box sliding along the faces is no evidence of lost contact;
  only the pad leaving its face is.  |g_i| is a strictly monotonic distance
  in the sense of the paper's Section V (docs/paper_reading.md).  A pad
  farther than `face_radius` from its grab point across the normal is off
  the face, open by its distance to the face's disc, wherever it is along
  the normal (a pad swinging through the face's plane a metre from the
  box is not touching it).

The value the selector decides on is

    P = min_i P_i,

so that eq. (9) with hysteresis reads: enter contact when BOTH pads are
confident (min P_i > delta_p), leave it only when at least one pad is
confidently open (min P_i <= delta_p_exit, with delta_p_exit small).  A pad
whose samples drop out keeps its held P_i (no evidence either way;
`drake_handover.confidence.windows`).

Input ports:
  system_state (3 k): the pads' positions [pad_0 xyz, ..., pad_{k-1} xyz].
  agent_state (3 k): the grab points, in the same order.
  valid (k): > 0.5 where that pad's grab point may be used.
  pad_normals (3 k): the pads' unit normals (``normal_gap`` only).
Output ports (slices of the state only):
  probability (1): min_i P_i, the value the selector decides on.
  probabilities (k): P_i.
  estimated_distance (1): max_i of the pads' distance estimates.
  mean_relative (3 k): the gated window-mean relative vectors r_i, stacked,
    of each pad's last FULL 3-D window (held, like P, while a window
    refills: dropouts are no evidence; NaN before the first); with
    ``normal_gap`` a second 3-D window per pad with the same gate keeps
    them.  The closing gate's evidence (`phases.near_evidence`).
  measured_distance (1): max_i of each pad's latest valid distance
    (||r_i|| or |g_i|; NaN before any), the input of the eq. (2) baselines:
    contact iff both pads are within delta.
State: two groups, written once per sample: each pad's window in that
window's layout (`windows.state_layout`), with ``normal_gap`` then each
pad's 3-D window of mean_relative; and the outputs above (probability,
probabilities, estimated_distance, measured_distance, mean_relative):
every output is a slice of it, and the port ``outputs`` is the group
itself (a C++ state port: `outputs_layout` names its slices).  The
windows themselves are plain-float scratch objects
(`windows.ScalarWindow`), loaded from the context only when its state is
not the one they last wrote (another context, or a state set from
outside).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from pydrake.systems.framework import BasicVector, LeafSystem

from drake_handover.confidence.probability import ConfidenceParams, DISTANCES
from drake_handover.errors import fail
from drake_handover.systems.confidence_estimator import (
    declare_update_and_outputs)
from drake_handover.confidence.windows import ScalarWindow, make_window

#: The dimension of one pad's position (the point distance's d).
PAD_DIM = DISTANCES["point"]


def face_normals(grabs, pad_normals) -> np.ndarray:
    """(k, 3) unit normals of the grab faces, into the box: for two pads
    the measured grab axis, n_0 = (grab_1 - grab_0) / |.|, n_1 = -n_0 (the
    box's measured orientation: the gap to the face PLANE, whatever the
    pad's offset along the face), signed like the pads' normals; the pads'
    own normals where the axis is not finite (or k != 2)."""
    g = np.asarray(grabs, float).reshape(-1, 3)
    n = np.asarray(pad_normals, float).reshape(-1, 3).copy()
    if len(g) == 2 and np.all(np.isfinite(g)):
        axis = g[1] - g[0]
        norm = np.linalg.norm(axis)
        if norm > 1e-9:
            axis = axis / norm
            for i, a in enumerate((axis, -axis)):
                n[i] = a if np.dot(a, n[i]) >= 0 else -a
    return n


def normal_gaps(pads, grabs, normals, pad_normals=None,
                radius: float = 0.0,
                face_radius: float = math.inf) -> np.ndarray:
    """(k,): the signed gap of each pad's surface to its face's plane,
    g_i = n_i . (pad_i - grab_i) + radius * sqrt(1 - (n_i . z_i)^2):
    the pad's centre's gap along the (normalised) face normal n_i, plus,
    for a pad tilted against the face (its own normal z_i, `pad_normals`),
    how much nearer its rim is (the pad as a disc of `radius`, m).
    Negative: open.  A zero or non-finite normal gives NaN (no evidence).

    Off the face: a pad whose centre lies farther than `face_radius` (m)
    from the grab point across the normal cannot touch the face, wherever
    it is along the normal; its gap is -hypot(g_i, e_i), e_i that excess
    (open, by its distance to the face's disc).  Over the face (e_i <= 0)
    g_i is unchanged."""
    r = (np.asarray(pads, float) - np.asarray(grabs, float)).reshape(-1, 3)
    n = np.asarray(normals, float).reshape(-1, 3)
    norm = np.linalg.norm(n, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        n = n / norm[:, None]
        along = np.sum(r * n, axis=1)
        g = along
        if pad_normals is not None and radius > 0:
            z = np.asarray(pad_normals, float).reshape(-1, 3)
            z = z / np.linalg.norm(z, axis=1)[:, None]
            cos = np.clip(np.abs(np.sum(n * z, axis=1)), 0.0, 1.0)
            g = g + radius * np.sqrt(1.0 - cos * cos)
        across = np.sqrt(np.maximum(
            np.sum(r * r, axis=1) - along * along, 0.0))
        excess = across - face_radius
        g = np.where(excess > 0, -np.hypot(g, excess), g)
    return np.where(norm > 1e-9, g, np.nan)


def _gaps_scalar(pads, grabs, pad_normals, radius: float,
                 face_radius: float = math.inf) -> list:
    """`normal_gaps(pads, grabs, face_normals(grabs, z), z, radius,
    face_radius)` in plain Python floats (the estimator's per-sample path:
    the same formulas, written out for 3-vectors)."""
    k = len(pads) // PAD_DIM
    normals = [pad_normals[3 * i:3 * i + 3] for i in range(k)]
    faces = list(normals)
    if k == 2 and all(map(math.isfinite, grabs)):
        ax, ay, az = grabs[3] - grabs[0], grabs[4] - grabs[1], \
            grabs[5] - grabs[2]
        norm = math.sqrt(ax * ax + ay * ay + az * az)
        if norm > 1e-9:
            ax, ay, az = ax / norm, ay / norm, az / norm
            for i, sign in ((0, 1.0), (1, -1.0)):
                zx, zy, zz = normals[i]
                a = (sign * ax, sign * ay, sign * az)
                faces[i] = (a if a[0] * zx + a[1] * zy + a[2] * zz >= 0
                            else (-a[0], -a[1], -a[2]))
    out = []
    for i in range(k):
        nx, ny, nz = faces[i]
        nn = math.sqrt(nx * nx + ny * ny + nz * nz)
        if not nn > 1e-9:
            out.append(math.nan)
            continue
        nx, ny, nz = nx / nn, ny / nn, nz / nn
        j = 3 * i
        rx, ry, rz = (pads[j] - grabs[j], pads[j + 1] - grabs[j + 1],
                      pads[j + 2] - grabs[j + 2])
        along = rx * nx + ry * ny + rz * nz
        gap = along
        if radius > 0:
            zx, zy, zz = normals[i]
            zn = math.sqrt(zx * zx + zy * zy + zz * zz)
            if not zn > 0:
                out.append(math.nan)
                continue
            cos = min(max(abs(nx * (zx / zn) + ny * (zy / zn)
                              + nz * (zz / zn)), 0.0), 1.0)
            gap = gap + radius * math.sqrt(1.0 - cos * cos)
        excess = math.sqrt(max(rx * rx + ry * ry + rz * rz - along * along,
                               0.0)) - face_radius
        if excess > 0:
            gap = -math.hypot(gap, excess)
        out.append(gap)
    return out


class PadConfidenceEstimator(LeafSystem):
    """P_i of eq. (8) for each of k pads (d = 3) and their minimum."""

    def __init__(self, params: ConfidenceParams, period: float,
                 pads: int = 2, offset: float = 0.0,
                 distance: str = "point", pad_radius: float = 0.0,
                 face_radius: float = math.inf):
        super().__init__()
        if distance not in DISTANCES:
            fail("distance", distance, " or ".join(DISTANCES))
        if params.dim != DISTANCES[distance]:
            fail("dim (d)", params.dim,
                 f"{DISTANCES[distance]} (one pad, distance {distance})")
        if not (isinstance(pads, int) and pads >= 1):
            fail("pads", pads, "an integer >= 1")
        if not period > 0:
            fail("period", period, "> 0")
        self._params, self._pads = params, pads
        if not (pad_radius >= 0 and math.isfinite(pad_radius)):
            fail("pad_radius", pad_radius, "a finite number >= 0")
        self._gap, self._radius = distance == "normal_gap", float(pad_radius)
        if not face_radius > 0:
            fail("face_radius", face_radius, "> 0 (m; inf: no limit)")
        self._face_radius = float(face_radius)
        self._windows = [make_window(params)[0] for _ in range(pads)]
        # The 3-D windows behind mean_relative: the criterion's own with
        # `point`, a second set (same window and gate) with `normal_gap`.
        # (The second set only serves the mean: the posterior's window.)
        point = (dataclasses.replace(params, dim=PAD_DIM, model="posterior",
                                     delta_in=0.0)
                 if self._gap else params)
        # Their P is never read: not computed (`with_probability`).
        self._points = ([ScalarWindow(point, with_probability=False)
                         for _ in range(pads)]
                        if self._gap else self._windows)
        n = PAD_DIM * pads
        self._system_state = self.DeclareVectorInputPort("system_state", n)
        self._agent_state = self.DeclareVectorInputPort("agent_state", n)
        self._valid = self.DeclareVectorInputPort("valid", pads)
        self._normals = (self.DeclareVectorInputPort("pad_normals", n)
                         if self._gap else None)
        # Two state groups: every window's flat state; the outputs.
        self._all = self._windows + (self._points if self._gap else [])
        initial = [w.state_list() for w in self._all]
        self._spans, offset_ = [], 0
        for flat in initial:
            self._spans.append((offset_, offset_ + len(flat)))
            offset_ += len(flat)
        # The outputs: probability (1), probabilities (k), estimated and
        # measured distance (1 + 1), mean_relative (3 k, NaN before the
        # first full window).
        self._out = offset_
        outputs = ([0.0] + [w.probability for w in self._windows]
                   + [_max_or_nan(w.estimated_distance
                                  for w in self._windows),
                      _max_or_nan(w.measured_distance
                                  for w in self._windows)]
                   + [math.nan] * n)
        self._group = self.DeclareDiscreteState(np.array(sum(initial, [])))
        self._outputs = self.DeclareDiscreteState(np.array(outputs))
        # Both groups as plain ints for the per-sample reads and writes.
        self._group_i, self._outputs_i = int(self._group), int(self._outputs)
        # The bytes of the state the scratch windows last wrote (loaded
        # from the context otherwise: any other context or a state set).
        self._written = None
        k = pads
        self._layout = (("probability", 1), ("probabilities", k),
                        ("estimated_distance", 1), ("measured_distance", 1),
                        ("mean_relative", n))
        self._mean_at = 3 + k
        ports, a = [], 0
        for name, size in self._layout:
            ports.append((name, size, self._slice_calc(a, a + size)))
            a += size
        declare_update_and_outputs(self, [self._outputs], period, offset,
                                   self._update, ports)
        # The outputs group itself, in C++: `outputs_layout` names its
        # slices (`chains.switching` splits it with a C++ Demultiplexer).
        self.DeclareStateOutputPort("outputs", self._outputs)

    @property
    def params(self) -> ConfidenceParams:
        return self._params

    def outputs_layout(self) -> tuple:
        """(name, size) of the slices of the `outputs` port, in order: the
        output ports of the same names."""
        return self._layout

    def _slice_calc(self, a: int, b: int):
        group = self._outputs

        def calc(context, output: BasicVector):
            output.SetFromVector(context.get_discrete_state(group).value()[a:b])
        return calc

    @property
    def windows(self) -> list:
        """How many windows and of which params the state holds, in its
        order: each pad's criterion window, then (``normal_gap``) each
        pad's 3-D window of mean_relative (`set_windows`)."""
        return [w.params for w in self._all]

    def set_windows(self, context, windows) -> None:
        """Write `windows` (window objects of `windows.make_window`, in the
        order of `windows`) into this system's `context`; the outputs
        follow from them, mean_relative is kept."""
        if [w.params for w in windows] != self.windows:
            raise ValueError("windows: allowed: one per entry of "
                             "`windows`, with those params")
        mean = context.get_discrete_state(self._outputs).value()[
            self._mean_at:].tolist()
        new = self._flat(windows, mean)
        context.SetDiscreteState(self._group, new[:self._out])
        context.SetDiscreteState(self._outputs, new[self._out:])

    def _update(self, context, discrete_state):
        state = context.get_discrete_state(self._group_i).get_value()
        outputs = context.get_discrete_state(self._outputs_i).get_value()
        if state.tobytes() + outputs.tobytes() != self._written:
            values = state.tolist()
            for w, (a, b) in zip(self._all, self._spans):
                w.set_state(values[a:b])
            mean = outputs[self._mean_at:].tolist()
        else:
            mean = self._mean
        pads = self._system_state.Eval(context).tolist()
        grabs = self._agent_state.Eval(context).tolist()
        valid = self._valid.Eval(context).tolist()
        t = context.get_time()
        k, windows, points = self._pads, self._windows, self._points
        rel, ok = [], []
        for i in range(k):
            j = PAD_DIM * i
            rel.append([pads[j] - grabs[j], pads[j + 1] - grabs[j + 1],
                        pads[j + 2] - grabs[j + 2]])
            ok.append(valid[i] > 0.5)
        if self._gap:
            z = self._normals.Eval(context).tolist()
            gaps = _gaps_scalar(pads, grabs, z, self._radius,
                                self._face_radius)
            for i in range(k):
                windows[i].update_floats([gaps[i]], ok[i], t)
                points[i].update_floats(rel[i], ok[i], t)
        else:
            for i in range(k):
                windows[i].update_floats(rel[i], ok[i], t)
        # mean_relative: the last full 3-D window's means, held.
        mean = list(mean)
        for i, w in enumerate(points):
            if w.full:
                if isinstance(w, ScalarWindow):
                    n = w.count
                    sx, sy, sz = w.sum_x
                    mean[PAD_DIM * i:PAD_DIM * (i + 1)] = (sx / n, sy / n,
                                                           sz / n)
                else:
                    mean[PAD_DIM * i:PAD_DIM * (i + 1)] = w.mean_vector
        self._mean = mean
        new = self._flat(self._all, mean)
        self._written = new.tobytes()
        o = self._out
        discrete_state.set_value(self._group_i, new[:o])
        discrete_state.set_value(self._outputs_i, new[o:])

    def _flat(self, windows, mean) -> np.ndarray:
        """The state vector of `windows` (as `self._all`) and the held
        `mean`: the windows' states, then the outputs."""
        flat = []
        for w in windows:
            flat += w.state_list()
        # The outputs, from the criterion's windows.
        probs, estimates, measured = [], [], []
        for w in windows[:self._pads]:
            probs.append(w.probability)
            estimates.append(w.estimated_distance)
            measured.append(w.measured_distance)
        flat.append(min(probs))
        flat += probs
        flat.append(_max_or_nan(estimates))
        flat.append(_max_or_nan(measured))
        flat += mean
        return np.fromiter(flat, float, len(flat))


def _max_or_nan(values) -> float:
    """max of the values; NaN if any is NaN (a pad not yet seen)."""
    values = list(values)
    for v in values:
        if v != v:
            return math.nan
    return max(values)
