"""The robots' own end-effector (pad) positions, from forward kinematics on
the joint encoders: the paper's x_k of eq. (8) for the
dual-arm experiment is the stacked pad positions (d = 6).

The encoders may be noisy: q~ = q + encoder_noise_std * w, w ~ N(0, I) from
the Gaussian random input port `noise` (only declared when the std is > 0;
`add_pad_forward_kinematics` wires a RandomSource), so the pad positions are
FK(q~).  Takes the arms-only control plant (state [q_l, q_r, v_l, v_r]) and
its pad frames; it does not import the world.
"""

import numpy as np

from pydrake.common import RandomDistribution
from pydrake.systems.framework import LeafSystem
from pydrake.systems.primitives import RandomSource


class PadForwardKinematics(LeafSystem):
    """Pad positions and outward normals from the arms' joint encoders.

    Input ports:
      robot_state    (2 nq) the arms-only plant's state [q, v] (28 for two
                     iiwa arms: q_left, q_right, v_left, v_right)
      noise          (nq) N(0, 1) random port, only if encoder_noise_std > 0
    Output ports (one 3-vector per frame, in the given frame order):
      pad_fk         (6 n) [pad_positions; pad_normals]
      pad_positions  (3 n) each frame's origin in the world
      pad_normals    (3 n) each frame's +z axis in the world
    """

    def __init__(self, plant, pad_frames, encoder_noise_std: float = 0.0):
        super().__init__()
        if encoder_noise_std < 0.0:
            raise ValueError(f"encoder_noise_std = {encoder_noise_std!r}; "
                             "allowed: >= 0")
        if len(pad_frames) == 0:
            raise ValueError("pad_frames is empty; allowed: >= 1 frame")
        self._plant = plant
        self._frames = list(pad_frames)
        self._plant_context = plant.CreateDefaultContext()
        self._nq = plant.num_positions()
        self._noise_std = float(encoder_noise_std)
        self._state_port = self.DeclareVectorInputPort(
            "robot_state", plant.num_multibody_states())
        self._noise_port = None
        if self._noise_std > 0.0:
            self._noise_port = self.DeclareVectorInputPort(
                "noise", self._nq, RandomDistribution.kGaussian)
        n = 3 * len(self._frames)
        # One forward kinematics per input change, for every output (not
        # per output, nor per event time: the outputs depend on the inputs
        # only).  `pad_fk` is the one Python calc; `add_world` splits it
        # with a C++ Demultiplexer, so that a reader of the positions or
        # the normals costs no further Python call.
        inputs = {self.input_port_ticket(self._state_port.get_index())}
        if self._noise_port is not None:
            inputs.add(self.input_port_ticket(self._noise_port.get_index()))
        self._fk_port = self.DeclareVectorOutputPort(
            "pad_fk", 2 * n, self._calc_fk, prerequisites_of_calc=inputs)
        fk = {self._fk_port.cache_entry().ticket()}
        self.DeclareVectorOutputPort(
            "pad_positions", n, self._calc_positions,
            prerequisites_of_calc=fk)
        self.DeclareVectorOutputPort(
            "pad_normals", n, self._calc_normals, prerequisites_of_calc=fk)

    def has_noise_port(self) -> bool:
        return self._noise_port is not None

    def _calc_fk(self, context, output):
        # [positions (3 n); normals (3 n)]: columns 3 and 2 of each
        # frame's [R | p] in the world.
        q = self._state_port.Eval(context)[:self._nq]
        if self._noise_port is not None:
            q = q + self._noise_std * self._noise_port.Eval(context)
        self._plant.SetPositions(self._plant_context, q)
        n = 3 * len(self._frames)
        fk = output.get_mutable_value()
        for k, frame in enumerate(self._frames):
            X = frame.CalcPoseInWorld(self._plant_context).GetAsMatrix34()
            fk[3 * k:3 * k + 3] = X[:, 3]
            fk[n + 3 * k:n + 3 * k + 3] = X[:, 2]

    def _calc_positions(self, context, output):
        fk = self._fk_port.Eval(context)
        output.SetFromVector(fk[:fk.size // 2])

    def _calc_normals(self, context, output):
        fk = self._fk_port.Eval(context)
        output.SetFromVector(fk[fk.size // 2:])


def add_pad_forward_kinematics(builder, plant, pad_frames,
                               encoder_noise_std: float = 0.0,
                               period: float = 0.001,
                               name: str = "pad_forward_kinematics"
                               ) -> PadForwardKinematics:
    """Add PadForwardKinematics and, when encoder_noise_std > 0, a Gaussian
    RandomSource sampled at `period` (the encoder rate) for its noise.
    Connect `robot_state` yourself."""
    fk = builder.AddSystem(
        PadForwardKinematics(plant, pad_frames, encoder_noise_std))
    fk.set_name(name)
    if fk.has_noise_port():
        source = builder.AddSystem(RandomSource(
            RandomDistribution.kGaussian, plant.num_positions(), period))
        source.set_name(f"{name}_noise")
        builder.Connect(source.get_output_port(0), fk.GetInputPort("noise"))
    return fk
