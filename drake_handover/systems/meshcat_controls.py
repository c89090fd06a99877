"""`ProbabilityColour`: the confidence P of eq. (8) as a colour in Meshcat.

Colours the given Meshcat paths (the true grab-point spheres drawn by
`MeshcatOverlays`) from red (P = 0) through yellow to green (P = 1) at the
visualizer's publish rate; while Meshcat is recording, each change is
recorded at the context time, so the replay shows it too.  `MeshcatControls`
(a plain helper, not a system) adds the live run's buttons and slider and
is polled by the run loop between simulation chunks.  `set_default_camera`
points Meshcat's default camera at the work cell.

Layer: systems.
"""

from __future__ import annotations

import numpy as np

from pydrake.systems.framework import EventStatus, LeafSystem


def probability_rgba(p: float) -> list[float]:
    """Red (0) -> yellow (0.5) -> green (1), opaque."""
    p = float(np.clip(p if np.isfinite(p) else 0.0, 0.0, 1.0))
    return [min(1.0, 2.0 * (1.0 - p)), min(1.0, 2.0 * p), 0.1, 0.95]


class ProbabilityColour(LeafSystem):
    """Input ``probability`` (1); publishes the colour of `paths`."""

    def __init__(self, meshcat, paths, publish_period: float):
        super().__init__()
        self._meshcat = meshcat
        self._paths = list(paths)
        self._last = None
        self.DeclareVectorInputPort("probability", 1)
        self.DeclarePeriodicPublishEvent(publish_period, 0.0, self._publish)
        self.DeclareInitializationPublishEvent(self._publish)

    def _publish(self, context):
        rgba = probability_rgba(self.get_input_port().Eval(context)[0])
        t = context.get_time()
        for path in self._paths:
            self._meshcat.SetProperty(path, "color", rgba, t)
        return EventStatus.Succeeded()


#: The default view (world frame, m): from the person's side (+x), to the
#: left (+y) and above, looking at the middle of the work cell, close
#: enough that the arms (x ~ 0), the table (x 0.35..0.95, y -0.5..0.5, top
#: z = 0.4) and the box at the hand-over point (~0.6, 0, 0.7) fill the
#: view of Meshcat's 75-degree perspective camera.
CAMERA_IN_WORLD = (1.8, 0.6, 1.45)
TARGET_IN_WORLD = (0.35, 0.0, 0.4)


def set_default_camera(meshcat) -> None:
    """Point Meshcat's default camera at the arms, the box and the table
    (live and, since it is part of the scene tree, in the replay)."""
    meshcat.SetCameraPose(camera_in_world=list(CAMERA_IN_WORLD),
                          target_in_world=list(TARGET_IN_WORLD))


class MeshcatControls:
    """The live run's controls: buttons "Push box" and "Stop", and a
    delta_p slider.  `poll()` returns (new push clicks, stop requested,
    slider value)."""

    PUSH, STOP, SLIDER = "Push box", "Stop", "delta_p"

    def __init__(self, meshcat, delta_p: float | None):
        self._meshcat = meshcat
        meshcat.AddButton(self.PUSH)
        meshcat.AddButton(self.STOP)
        self._has_slider = delta_p is not None
        if self._has_slider:
            meshcat.AddSlider(self.SLIDER, 0.5, 0.9999, 0.0001, delta_p)
        self._pushes = 0

    def poll(self):
        clicks = self._meshcat.GetButtonClicks(self.PUSH)
        new, self._pushes = clicks - self._pushes, clicks
        stop = self._meshcat.GetButtonClicks(self.STOP) > 0
        value = (self._meshcat.GetSliderValue(self.SLIDER)
                 if self._has_slider else None)
        return new, stop, value

    def close(self):
        for name in (self.PUSH, self.STOP):
            self._meshcat.DeleteButton(name)
        if self._has_slider:
            self._meshcat.DeleteSlider(self.SLIDER)
