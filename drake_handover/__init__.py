"""drake_handover: confidence-based contact transitions for a dual-arm
hand-over, as one Drake systems diagram.

The Python API, in the style of Drake's hardware_sim (`MakeHardwareStation`):

    import drake_handover as dh
    scenario = dh.load_scenario("handover", overrides={"seed": 3})
    station = dh.build(scenario)               # the diagram, named parts
    simulator = dh.make_simulator(station)     # seeded from scenario.seed
    metrics = dh.simulate(station, simulator)  # to the scenario's end
    print(metrics["success"], metrics["detection_delay_s"])

  load_scenario(name_or_path, scenario_name=, scenario_text=, seed=,
      overrides=)   a packaged scenario's name ("handover", see
      scenario_names()) or a YAML file, with YAML text and/or a dict of
      overrides on top; validated (ScenarioError names a bad field).
  build(scenario, meshcat=None, selector=None) -> Station: the kind's
      diagram (handover, takeback or hold), its named parts (station.parts,
      station.system(name)) and output ports (station.ports,
      station.port(name)); `selector` is a LeafSystem of yours instead
      of the rule's (hand-over; chains/switching.py says what it needs).
  make_simulator(station, seed=None) -> Simulator: scenario.simulator
      (Drake's SimulatorConfig) applied and every random source seeded
      (runner.seed_random_sources) from scenario.seed, or `seed`.
  simulate(station, simulator=None, duration_s=None) -> dict: advance
      for `duration_s` simulated seconds from where the simulator is, or
      (None) to the scenario's end (duration_s, or earlier when the job is
      done: the hand-over ends after the retreat), and return the metrics
      (docs/outputs.md).  Call it again to go on.
  run(scenario, out_dir) -> dict: what `drake-handover run` does, any
      kind: simulate, write metrics.json and the figures into out_dir.

Layers (each uses only those below it):
  scenario/, results.py, plots.py, resources.py    config, output, data
  confidence/, planning/, control/, scene/          numerics, plant, truth
  systems/                                          one LeafSystem per block
  chains/                                           sub-diagrams (add_*)
  jobs/ (paper_1d, world, reach, hold, handover,
         takeback)                                  one diagram per kind
  runner.py                                         the one simulation runner
  studies/                                          many seeds
  cli.py                                            the command line
  __init__.py (this API)                            beside the command line

The imports are inside the functions: `import drake_handover` stays cheap.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Optional

__version__ = "0.1.0"

__all__ = ["Station", "build", "load_scenario", "make_simulator", "run",
           "scenario_names", "simulate"]

#: The kinds `build` makes a Station of (`run` takes every kind).
STATION_KINDS = ("handover", "takeback", "hold")


def scenario_names() -> list:
    """The packaged scenarios' names ("handover", "takeback", ...)."""
    from drake_handover.resources import scenario_names as names
    return names()


def load_scenario(name_or_path=None, *, scenario_name: Optional[str] = None,
                  scenario_text: Optional[str] = None,
                  seed: Optional[int] = None,
                  overrides: Optional[dict] = None):
    """A validated Scenario: the packaged scenario `name_or_path` names,
    or that YAML file (None: the defaults), then `scenario_text` (YAML,
    as --scenario_text), then `overrides` (a nested dict, e.g.
    {"world": {"box_mass": 2.0}}), then `seed`.  Raises ScenarioError
    (one line naming the field and what is allowed)."""
    from drake_handover.scenario.loading import apply_scenario_text
    from drake_handover.scenario.loading import load_scenario as load
    scenario = load(name_or_path, scenario_name=scenario_name,
                    scenario_text=scenario_text, seed=seed)
    if overrides:
        import yaml
        scenario = apply_scenario_text(
            scenario, yaml.safe_dump(dict(overrides)), "overrides")
        if seed is not None:
            scenario.seed = seed
    return scenario


@dataclass
class Station:
    """A built diagram: `diagram`, the `scenario` it was built from, the
    job's named `parts` (HandoverParts or TakebackParts: world, planner,
    supervisor, estimator, selector, ...) and `ports`, the output ports
    worth reading or logging, by name."""
    diagram: Any
    scenario: Any
    parts: Any
    ports: dict = field(default_factory=dict)

    def port(self, name: str):
        """The output port `name` (one of `ports`); KeyError lists them."""
        try:
            return self.ports[name]
        except KeyError:
            raise KeyError(f"no port {name!r}; allowed: "
                           + ", ".join(sorted(self.ports))) from None

    def system(self, name: str):
        """The diagram's subsystem `name` ("selector", "plant", ...)."""
        return self.diagram.GetSubsystemByName(name)

    def log(self, name: str, simulator):
        """(times, data) of the job's own log `name` (one of
        parts.logs: "probability", "mode", "phase", "robot", "box", ...)
        in `simulator`'s context; data has one row per logged value."""
        logs = self.parts.logs
        if name not in logs:
            raise KeyError(f"no log {name!r}; allowed: "
                           + ", ".join(sorted(logs)))
        log = logs[name].FindLog(simulator.get_context())
        return log.sample_times(), log.data()


def _handover_ports(parts) -> dict:
    w, sup = parts.world, parts.supervisor
    return {"robot_state": w.robot_state, "box_state": w.box_state,
            "body_poses": w.body_poses,
            **{name: port for name, port in w.ports.items()
               if isinstance(name, str)},
            "probability": parts.estimator.GetOutputPort("probability"),
            "mode": parts.selector.GetOutputPort("mode"),
            "phase": sup.GetOutputPort("phase"),
            "desired_object_state": sup.GetOutputPort(
                "desired_object_state")}


def build(scenario, meshcat=None, selector=None) -> Station:
    """The diagram of `scenario` (its kind: handover, takeback or hold)
    as a Station; with a Meshcat, visualized in it.  `selector` replaces the
    hand-over's switching rule by a LeafSystem of yours."""
    from drake_handover.scenario import ScenarioError
    if scenario.kind == "handover":
        from drake_handover.jobs.handover import build_handover_diagram
        diagram, parts = build_handover_diagram(scenario, meshcat=meshcat,
                                                selector=selector)
        return Station(diagram, scenario, parts, _handover_ports(parts))
    if scenario.kind == "takeback" and selector is None:
        from drake_handover.jobs.takeback import build_takeback
        parts = build_takeback(scenario, meshcat=meshcat)
        w = parts.world
        return Station(parts.diagram, scenario, parts, {
            "robot_state": w.robot_state, "box_state": w.box_state,
            "mode": parts.selector.GetOutputPort("mode"),
            "share": parts.support.GetOutputPort("share"),
            "support_probability": parts.support.GetOutputPort(
                "probability")})
    if scenario.kind == "hold" and selector is None:
        from drake_handover.jobs.hold import build_hold
        hd = build_hold(scenario, meshcat=meshcat)
        w = hd.world
        return Station(hd.diagram, scenario, hd, {
            "robot_state": w.robot_state, "box_state": w.box_state,
            "mode": hd.selector.GetOutputPort("mode")})
    allowed = ("kind handover (with or without a selector), takeback, hold"
               if selector is None or scenario.kind not in STATION_KINDS
               else "a selector for kind handover only")
    raise ScenarioError(f"build: kind {scenario.kind!r} has no Station; "
                        f"allowed: {allowed}; run(scenario, out_dir) runs "
                        "every kind")


def make_simulator(station: Station, seed: Optional[int] = None):
    """A Simulator of the station's diagram: scenario.simulator applied
    (ApplySimulatorConfig, as fast as it goes: no real-time rate) and every
    random source of the diagram seeded from scenario.seed (or `seed`),
    so the same seed gives the same numbers."""
    from drake_handover.runner import make_simulator as _make
    return _make(station.diagram, station.scenario, None, False, seed)


def simulate(station: Station, simulator=None,
             duration_s: Optional[float] = None) -> dict:
    """Advance `simulator` (None: a new `make_simulator(station)`) by
    `duration_s` simulated seconds, or (None) to the scenario's end, and
    return the metrics of everything simulated so far (the same dict as
    metrics.json: docs/outputs.md)."""
    import math
    from drake_handover.runner import chunk_times
    if simulator is None:
        simulator = make_simulator(station)
    context = simulator.get_mutable_context()
    sc, kind = station.scenario, station.scenario.kind
    finished = None
    if kind == "handover":
        from drake_handover.jobs.handover import compute_metrics, finished
    elif kind == "hold":
        from drake_handover.jobs.hold import compute_metrics
    else:
        from drake_handover.jobs.takeback import compute_metrics
    start = float(context.get_time())
    wall0 = time.perf_counter()
    if duration_s is None:
        end = float(sc.duration_s)
        # In 0.1 s chunks, to stop where the job is done (as the CLI).
        for t in chunk_times(max(end - start, 0.0), 0.1):
            simulator.AdvanceTo(start + t)
            if finished is not None and finished(station.parts, context):
                break
    else:
        if not (duration_s >= 0 and math.isfinite(duration_s)):
            from drake_handover.scenario import ScenarioError
            raise ScenarioError(f"simulate: duration_s = {duration_s!r}; "
                                "allowed: a finite number of seconds >= 0")
        simulator.AdvanceTo(start + float(duration_s))
    wall = time.perf_counter() - wall0
    sim = float(context.get_time())
    metrics, _ = compute_metrics(station.parts, context, wall, sim)
    metrics["status"] = "completed"
    return metrics


def run(scenario, out_dir, progress: bool = False) -> dict:
    """Run `scenario` (any kind) as `drake-handover run` does: simulate,
    write metrics.json, the figures and the replay into `out_dir` (made if
    needed); return the metrics."""
    from pathlib import Path
    from drake_handover.jobs import job
    from drake_handover.results import RunOptions, write_metrics
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    metrics = job(scenario.kind).run(scenario, RunOptions(
        out_dir=out, progress=progress))
    write_metrics(out, metrics)
    return metrics
