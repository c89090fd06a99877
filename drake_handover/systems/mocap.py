"""The noisy motion capture of the box (Section IV: 240 Hz, markers 17 cm
inside the box; Fig. 5: occlusions and wrong samples).

Two markers sit `marker_offset` inside the box from the grab faces, on each
face's normal: marker_i = X_WB (p_BG_i - offset z_BG_i), with G_i the grab
frame (`grab_left`, `grab_right`; +z the outward face normal).  Each sample
(zero-order hold at `rate_hz`) measures each marker with i.i.d. Gaussian
noise of std `noise_std` per axis, and the box's orientation with a
rotation-vector noise of std `orientation_noise_std`; the mocap reports the
grab points computed from the measured pose,
grab_i = marker~_i + offset R~_WB z_BG_i.  With zero orientation noise the
grab-point noise is exactly the marker noise (sigma per axis).

Errors: while an end-effector pad (input `pad_positions`) is within
`occlusion_radius` of a marker, that marker's sample drops out with
probability `occlusion_probability` (the outputs hold the last value and its
`valid` flag is 0).  A sample is wrong (an outlier, moved by
`outlier_magnitude` in a uniformly random direction) with probability
`outlier_probability`, plus `occlusion_outlier_probability` while occluded.
Latency: the outputs are the sample taken round(latency_s * rate_hz) periods
earlier (invalid until then).

All random draws come from the random input ports `noise` (Gaussian) and
`uniform` (uniform), so `diagram.SetRandomContext(context,
RandomGenerator(seed))` fixes them (use `add_mocap`).
"""

import math

import numpy as np

from pydrake.common import RandomDistribution
from pydrake.systems.framework import EventStatus, LeafSystem
from pydrake.systems.primitives import RandomSource

from drake_handover.control.free_body import rotation_of_quaternion
from drake_handover.control.packing import packed_slices
from drake_handover.control.rotation import exp_rotation
from drake_handover.scenario import MocapConfig

# One sample: grab points (6), markers (6), valid flags (2); the first
# place of each (the ring of samples is read on plain lists).
_SAMPLE_FIELDS, _SAMPLE = packed_slices(
    (("grab_points", 6), ("markers", 6), ("valid", 2)))
_GRAB, _MARKERS, _VALID = (_SAMPLE_FIELDS[name].start
                           for name in ("grab_points", "markers", "valid"))
# Gaussian draws per sample: marker noise (2 x 3), outlier directions
# (2 x 3), orientation noise (3).
NUM_GAUSSIAN = 15
# Uniform draws per sample: drop-out (2), outlier (2).
NUM_UNIFORM = 4


class Mocap(LeafSystem):
    """The mocap: grab points of the box from two noisy markers.

    Input ports:
      state          plant.get_state_output_port() (the true box pose: the
                     box's floating positions)
      pad_positions  (6) the pads' [left xyz, right xyz] in the world, for
                     occlusion (e.g. PadForwardKinematics); unconnected: no
                     end-effector ever occludes
      noise          (15) N(0, 1) random port
      uniform        (4) U(0, 1) random port
    Output ports (zero-order hold, from the state only):
      grab_points    (6) measured [grab_left xyz, grab_right xyz], world
      markers        (6) measured [marker_left xyz, marker_right xyz], world
      valid          (2) 1 where that marker's latest sample is valid
      all_valid      (1) 1 when both are (the d = 6 criterion's `valid`)
      sample         (15) [grab_points, markers, valid, all_valid]: the
                     same values as one C++ state port (`add_world`
                     splits it)
    """

    def __init__(self, config: MocapConfig, box_body, grab_frames):
        super().__init__()
        if len(grab_frames) != 2:
            raise ValueError(f"grab_frames has {len(grab_frames)} entries; "
                             "allowed: exactly 2 (left, right)")
        if not box_body.is_floating_base_body():
            raise ValueError(f"body {box_body.name()!r} is not a free body; "
                             "allowed: a floating base body")
        self._config = config
        plant = box_body.GetParentPlant()
        # The box's [quaternion wxyz, p_WB] in the plant's state [q, v].
        self._q_start = box_body.floating_positions_start()
        self._period = 1.0 / config.rate_hz
        offset = config.marker_offset
        self._p_BM = []    # marker positions in the box frame
        self._n_B = []     # face normals in the box frame
        for frame in grab_frames:
            if frame.body().index() != box_body.index():
                raise ValueError(f"grab frame {frame.name()!r} is not on "
                                 f"body {box_body.name()!r}")
            X_BG = frame.GetFixedPoseInBodyFrame()
            n = np.array(X_BG.rotation().matrix()[:, 2])
            self._n_B.append(n)
            self._p_BM.append(np.array(X_BG.translation()) - offset * n)
        # Both markers and normals stacked (2 x 3), for one product each.
        self._P_BM = np.array(self._p_BM)
        self._N_B = np.array(self._n_B)
        self._latency_samples = int(round(config.latency_s * config.rate_hz))
        self._slots = self._latency_samples + 1

        self._state_port = self.DeclareVectorInputPort(
            "state", plant.num_multibody_states())
        self._pads_port = self.DeclareVectorInputPort("pad_positions", 6)
        self._noise_port = self.DeclareVectorInputPort(
            "noise", NUM_GAUSSIAN, RandomDistribution.kGaussian)
        self._uniform_port = self.DeclareVectorInputPort(
            "uniform", NUM_UNIFORM, RandomDistribution.kUniform)

        # A ring of samples, oldest first (the output is the oldest), then a
        # flag: 1 while the newest sample is the provisional one taken at
        # initialization; the periodic sample at that same instant (t = 0)
        # replaces it instead of shifting the ring, so that the latency stays
        # exactly `latency_samples`.  One group: one read per sample.
        self._ring_size = self._slots * _SAMPLE
        self._buffer = self.DeclareDiscreteState(self._ring_size + 1)
        # What the outputs show, written with the ring: its oldest sample
        # (grab points, markers, valid) and all_valid; `sample` is this
        # group itself, in C++ (`add_world` splits it with a C++
        # Demultiplexer: no Python call to read the mocap).
        self._out = self.DeclareDiscreteState(_SAMPLE + 1)
        # Both groups as plain ints for the per-sample reads and writes.
        self._buffer_i, self._out_i = int(self._buffer), int(self._out)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        # Offset 0, like the RandomSources, so that both fire at exactly the
        # same times and each sample reads a fresh draw.
        self.DeclarePeriodicDiscreteUpdateEvent(
            self._period, 0.0, self._sample_event)

        state = {self.discrete_state_ticket(self._out)}
        self.DeclareVectorOutputPort(
            "grab_points", 6, self._output_slice(_GRAB, 6),
            prerequisites_of_calc=state)
        self.DeclareVectorOutputPort(
            "markers", 6, self._output_slice(_MARKERS, 6),
            prerequisites_of_calc=state)
        self.DeclareVectorOutputPort(
            "valid", 2, self._output_slice(_VALID, 2),
            prerequisites_of_calc=state)
        self.DeclareVectorOutputPort(
            "all_valid", 1, self._output_slice(_SAMPLE, 1),
            prerequisites_of_calc=state)
        self.DeclareStateOutputPort("sample", self._out)

    def period(self) -> float:
        """The sampling period, 1 / rate_hz."""
        return self._period

    def latency_samples(self) -> int:
        """The latency in whole samples."""
        return self._latency_samples

    # ------------------------------------------------------------ sampling
    def _take_sample(self, context, previous: list) -> list:
        """One new sample; `previous` is the latest sample (held on a drop).
        Plain floats where numpy would only add calls; the products with
        rotations stay numpy's (the same bits as ever)."""
        c = self._config
        x = self._state_port.Eval(context)
        i = self._q_start
        R_WB = np.array(rotation_of_quaternion(*x[i:i + 4].tolist()))
        markers = (x[i + 4:i + 7] + self._P_BM @ R_WB.T).tolist()
        w = self._noise_port.Eval(context)
        u = self._uniform_port.Eval(context).tolist()
        # occluded[i]: a pad within the radius of marker i.
        occluded = [False, False]
        if self._pads_port.HasValue(context):
            pads = self._pads_port.Eval(context).tolist()
            radius = c.occlusion_radius
            for i, (mx, my, mz) in enumerate(markers):
                for k in (0, 3):
                    dx, dy, dz = (pads[k] - mx, pads[k + 1] - my,
                                  pads[k + 2] - mz)
                    if math.sqrt(dx * dx + dy * dy + dz * dz) < radius:
                        occluded[i] = True
        noise = w.tolist()
        if c.orientation_noise_std > 0.0:
            std_r = c.orientation_noise_std
            R_meas = exp_rotation([std_r * a for a in noise[12:15]]) @ R_WB
        else:
            R_meas = R_WB               # exp(0) = I exactly
        std = c.noise_std
        offsets = (c.marker_offset * (self._N_B @ R_meas.T)).tolist()
        sample = list(previous)
        for i in range(2):
            if occluded[i] and u[i] < c.occlusion_probability:
                sample[_VALID + i] = 0.0
                continue
            m = [markers[i][k] + std * noise[3 * i + k] for k in range(3)]
            p_out = c.outlier_probability
            if occluded[i]:
                p_out += c.occlusion_outlier_probability
            if u[2 + i] < p_out:
                direction = w[6 + 3 * i:9 + 3 * i]
                norm = np.linalg.norm(direction)
                direction = (direction / norm if norm > 1e-12
                             else np.array([1.0, 0.0, 0.0]))
                m = (np.array(m) + c.outlier_magnitude * direction).tolist()
            sample[_MARKERS + 3 * i:_MARKERS + 3 * i + 3] = m
            sample[_GRAB + 3 * i:_GRAB + 3 * i + 3] = [
                m[k] + offsets[i][k] for k in range(3)]
            sample[_VALID + i] = 1.0
        return sample

    def _initialize(self, context, discrete_state):
        sample = self._take_sample(context, [0.0] * _SAMPLE)
        older = list(sample)
        older[_VALID:_VALID + 2] = 0.0, 0.0
        ring = older * (self._slots - 1) + sample
        discrete_state.set_value(self._buffer_i, ring + [1.0])
        self._write_output(discrete_state, ring)
        return EventStatus.Succeeded()

    def _sample_event(self, context, discrete_state):
        # The ring as plain floats: slices and concatenation of lists.
        x = context.get_discrete_state(self._buffer_i).get_value().tolist()
        n = self._ring_size
        if x[n] > 0.5:
            # The provisional sample of t = 0 is replaced, not shifted.
            previous = (x[n - 2 * _SAMPLE:n - _SAMPLE] if self._slots > 1
                        else [0.0] * _SAMPLE)
            new = x[:n - _SAMPLE] + self._take_sample(context, previous)
        else:
            new = x[_SAMPLE:n] + self._take_sample(context, x[n - _SAMPLE:n])
        self._write_output(discrete_state, new)
        new.append(0.0)
        discrete_state.set_value(self._buffer_i, new)
        return EventStatus.Succeeded()

    def _write_output(self, discrete_state, ring: list) -> None:
        """The output group from the new ring (its samples, a list): its
        oldest sample, then all_valid (1 when both markers' flags are)."""
        out = ring[:_SAMPLE]
        out.append(1.0 if ring[_VALID] > 0.5 and ring[_VALID + 1] > 0.5
                   else 0.0)
        discrete_state.set_value(self._out_i, out)

    # -------------------------------------------------------------- outputs
    def _output_slice(self, start: int, size: int):
        def calc(context, output):
            out = context.get_discrete_state(self._out).get_value()
            output.SetFromVector(out[start:start + size])
        return calc


def add_mocap(builder, config: MocapConfig, plant, box_body, grab_frames,
              name: str = "mocap") -> Mocap:
    """Add the mocap wired to `plant.get_state_output_port()`, plus its
    two RandomSources (Gaussian and uniform, at the mocap's period).  Connect
    `pad_positions` yourself (e.g. from PadForwardKinematics)."""
    mocap = builder.AddSystem(Mocap(config, box_body, grab_frames))
    mocap.set_name(name)
    gauss = builder.AddSystem(RandomSource(
        RandomDistribution.kGaussian, NUM_GAUSSIAN, mocap.period()))
    gauss.set_name(f"{name}_noise")
    unif = builder.AddSystem(RandomSource(
        RandomDistribution.kUniform, NUM_UNIFORM, mocap.period()))
    unif.set_name(f"{name}_uniform")
    builder.Connect(gauss.get_output_port(0), mocap.GetInputPort("noise"))
    builder.Connect(unif.get_output_port(0), mocap.GetInputPort("uniform"))
    builder.Connect(plant.get_state_output_port(),
                    mocap.GetInputPort("state"))
    return mocap
