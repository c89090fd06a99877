"""The one simulation runner of every job.

    record = run_simulation(diagram, scenario, meshcat=m, live=True,
                            progress=True, html=path, controls=c,
                            on_chunk=f)

  * builds the Simulator, applies `scenario.simulator` (Drake's
    SimulatorConfig) with ApplySimulatorConfig (a job may pass its own
    `config`); its target_realtime_rate applies to live runs only, which
    run at `visualization.realtime_rate`;
  * seeds every random source (`seed_random_sources`: each RandomSource
    the next draw of RandomGenerator(seed)), seed = scenario.seed unless
    given;
  * advances to scenario.duration_s in chunks of `chunk_s` (t_k =
    min(D, k D / ceil(D / chunk_s))), calling on_chunk(t, context) after
    each and updating the progress line (the achieved real-time rate;
    live runs also show the rate over the last second and the target);
  * live, with `controls` (LiveControls): polls the Meshcat buttons and
    slider once per chunk: "Push box" applies the push for its duration,
    the delta_p slider sets the entry threshold, "Stop" ends the run;
  * live (or with a `meshcat` and `html`), records the run with Meshcat's
    recording (StartRecording at the visualizer's publish rate) and, when
    the simulation ends (also after a stop, an interrupt or a failure),
    publishes it as the page's animation (scrub it in "Animations") and
    writes the self-contained replay to `html`;
  * live, prints each control it applied ("live: ...", stdout), so a user
    and a test see what the run did and when;
  * `serve_until_closed(meshcat)`, after a live run, keeps the page
    serving the final state and the recording until its "Close" button or
    SIGINT/SIGTERM;
  * SIGINT/SIGTERM and exceptions during the run end it; the RunRecord's
    status is "completed", "stopped" (Meshcat Stop), "interrupted"
    (signal) or "failed: <one line>", and the jobs compute their metrics
    from whatever was simulated.

Layer: above the jobs' composition (imports the bottom layer and
chains.world's Meshcat helpers).
"""

from __future__ import annotations

import copy
import math
import signal
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Optional

import numpy as np

from pydrake.common import RandomGenerator
from pydrake.systems.framework import Diagram
from pydrake.systems.primitives import RandomSource
from pydrake.systems.analysis import (ApplySimulatorConfig, Simulator,
                                      SimulatorConfig)

from drake_handover.chains.station import start_recording, write_replay
from drake_handover.results import ProgressLine

#: Chunk lengths (simulated seconds) of headless and live runs.
CHUNK_S = 0.1
LIVE_CHUNK_S = 0.05

COMPLETED, STOPPED, INTERRUPTED = "completed", "stopped", "interrupted"


@dataclass
class LiveControls:
    """What the live Meshcat controls act on, made by the job.

    source: poll() -> (new pushes, stop pressed, slider value or None) and
    close() (MeshcatControls, or a test double); push(context, on) applies
    (on) or removes the push force; entry_threshold(context) and
    set_entry_threshold(context, value) read/set the selector's delta_p
    (None: the rule has no threshold)."""
    source: Any
    push: Optional[Callable] = None
    push_duration_s: float = 0.2
    entry_threshold: Optional[Callable] = None
    set_entry_threshold: Optional[Callable] = None
    # push_probe(context) -> vector whose change over a push shows it worked
    # (the box's velocity); logged as "push_box_dv_mps".
    push_probe: Optional[Callable] = None


@dataclass
class RunRecord:
    """What a run did: the simulator and its context (at the end), wall and
    simulated seconds, the status, and the live controls' log ({"pushes",
    "entry_threshold", "stopped", "max_connections", "push_box_dv_mps"},
    None when not live)."""
    simulator: Simulator
    context: Any
    wall_s: float
    sim_s: float
    status: str
    # Process CPU seconds of the simulation loop (Initialize to the end).
    cpu_s: float = float("nan")
    controls_log: Optional[dict] = None
    # The signal that interrupted the run (signal.SIGINT/SIGTERM), or None.
    signal: Optional[int] = None
    # The exception that failed the run, or None.
    error: Optional[BaseException] = field(default=None, repr=False)

    @property
    def ok(self) -> bool:
        return self.status in (COMPLETED, STOPPED)

    def fields(self) -> dict:
        """The metrics every job reports about the run itself."""
        out = {"status": self.status}
        if self.signal is not None:
            out["signal"] = signal.Signals(self.signal).name
        if self.controls_log is not None:
            out["controls"] = dict(self.controls_log)
        return out


def one_line(error: BaseException) -> str:
    """An exception as "failed: <Type: message>" on one line."""
    text = " ".join(str(error).split())
    return f"failed: {type(error).__name__}" + (f": {text}" if text else "")


class _Interrupt(Exception):
    """Raised by our signal handler inside the run."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class _Signals:
    """SIGINT/SIGTERM raise _Interrupt while the run lasts (main thread
    only; elsewhere the process's handlers stay)."""

    def __enter__(self):
        self._old = {}
        if threading.current_thread() is threading.main_thread():
            for s in (signal.SIGINT, signal.SIGTERM):
                self._old[s] = signal.signal(s, self._handle)
        return self

    @staticmethod
    def _handle(signum, frame):
        raise _Interrupt(signum)

    def __exit__(self, *exc):
        for s, old in self._old.items():
            signal.signal(s, old)
        return False


def _event(text: str) -> None:
    """One line on stdout about what a live run did."""
    print(f"live: {text}", flush=True)


#: The button of the page while it serves after the run.
CLOSE = "Close"


def serve_until_closed(meshcat, poll_s: float = 0.1) -> Optional[int]:
    """After a live run: keep Meshcat serving (the final state, and the
    recording as the page's animation) until the page's "Close" button is
    clicked or SIGINT/SIGTERM arrives.  Returns the signal, or None for
    Close."""
    meshcat.AddButton(CLOSE)
    signum = None
    with _Signals():
        try:
            # (Said once the handlers are in: a SIGINT sent on reading
            # this line must end the serving, not the program.)
            print(f"Meshcat keeps serving the final state and the recording "
                  f"at {meshcat.web_url()} (Animations: play or scrub); "
                  f"Ctrl-C or the page's {CLOSE} button ends it", flush=True)
            while meshcat.GetButtonClicks(CLOSE) == 0:
                time.sleep(poll_s)
        except _Interrupt as e:
            signum = e.signum
        except KeyboardInterrupt:
            signum = int(signal.SIGINT)
    meshcat.DeleteButton(CLOSE)
    return signum


def chunk_times(duration_s: float, chunk_s: float) -> list:
    """The chunk ends t_k = min(D, k D / n), n = ceil(D / chunk_s)."""
    steps = max(1, int(math.ceil(duration_s / chunk_s)))
    return [min(duration_s, k * duration_s / steps)
            for k in range(1, steps + 1)]


class Replay:
    """Meshcat's recording of a run (live, or with a `meshcat` and `html`):
    started before the run at the visualizer's publish rate; at its end
    (also after a stop, an interrupt or a failure) published as the page's
    animation and written to `html` as the self-contained replay."""

    def __init__(self, meshcat, scenario, live: bool, html):
        self._meshcat, self._html = meshcat, html
        self.on = meshcat is not None and (html is not None or live)
        if self.on:
            start_recording(meshcat, scenario, live)

    def finish(self) -> None:
        if self.on:
            write_replay(self._meshcat, self._html)


class LiveSession:
    """The live controls during a run (module doc): `poll` once per chunk
    applies the new pushes for their duration, the delta_p slider and
    Stop, prints each ("live: ...") and keeps the log of RunRecord's
    `controls_log`."""

    def __init__(self, controls: LiveControls, meshcat):
        self._c, self._meshcat = controls, meshcat
        self.log = {"pushes": 0, "entry_threshold": None, "stopped": False,
                    "max_connections": 0, "push_box_dv_mps": None}
        self._push_until, self._probe0 = -1.0, None

    def prepare(self, context) -> None:
        """Before the run: no push."""
        if self._c.push is not None:
            self._c.push(context, False)

    def start(self, context) -> None:
        """After Initialize: the entry threshold it starts from."""
        if self._c.entry_threshold is not None:
            self.log["entry_threshold"] = float(
                self._c.entry_threshold(context))

    def _probe_change(self, context) -> None:
        # The largest change of the probe since the push began, over the
        # chunk ends while it lasts.
        c = self._c
        if c.push_probe is not None and self._probe0 is not None:
            change = float(np.linalg.norm(c.push_probe(context)
                                          - self._probe0))
            self.log["push_box_dv_mps"] = max(
                self.log["push_box_dv_mps"] or 0.0, change)

    def poll(self, t: float, context) -> bool:
        """Apply the controls at chunk end t; True when Stop was pressed."""
        c, log = self._c, self.log
        new_pushes, stop, value = c.source.poll()
        if self._meshcat is not None:
            log["max_connections"] = max(
                log["max_connections"],
                int(self._meshcat.GetNumActiveConnections()))
        if new_pushes > 0 and c.push is not None:
            log["pushes"] += int(new_pushes)
            _event(f"Push box at t = {t:.2f} s (push {log['pushes']})")
            self._push_until = t + c.push_duration_s
            if c.push_probe is not None:
                self._probe0 = np.array(c.push_probe(context))
            c.push(context, True)
        elif self._push_until >= 0:
            self._probe_change(context)
            if self._push_until <= t:
                self._push_until = -1.0
                c.push(context, False)
                _event(f"push ended at t = {t:.2f} s")
        if (value is not None and c.set_entry_threshold is not None
                and abs(value - c.entry_threshold(context)) > 1e-9):
            c.set_entry_threshold(context, float(value))
            log["entry_threshold"] = float(value)
            _event(f"delta_p = {float(value):.4f} at t = {t:.2f} s")
        if stop:
            _event(f"Stop at t = {t:.2f} s")
            log["stopped"] = True
            if self._push_until >= 0:
                self._probe_change(context)
        return bool(stop)

    def close(self) -> None:
        self._c.source.close()

    def report_end(self, context, status: str) -> None:
        _event(f"simulation ended at t = {context.get_time():.2f} s "
               f"({status})")


class _NoSession:
    """The live session of a run without live controls: nothing to do."""
    log = None

    def prepare(self, context) -> None:
        pass

    start = prepare

    def poll(self, t: float, context) -> bool:
        return False

    def close(self) -> None:
        pass

    def report_end(self, context, status: str) -> None:
        pass


class _Progress:
    """The progress line: `progress` a bool (our ProgressLine) or a
    callable(t, extra) of the caller's; live, also the rate over the last
    second or so (the average since the start hides a run that falls
    behind late) and the target rate."""

    def __init__(self, progress, duration: float, label: str,
                 may_end_early: bool, live_target: Optional[float]):
        if callable(progress):
            self._line, self._update = None, progress
        else:
            self._line = ProgressLine(duration, label, enabled=bool(progress),
                                      may_end_early=may_end_early)
            self._update = self._line.update
        self._target = live_target
        self._t_prev, self._wall_prev = 0.0, time.perf_counter()
        self._recent = 0.0

    def update(self, t: float, extra: str) -> None:
        if self._target is not None:
            now = time.perf_counter()
            if now - self._wall_prev >= 1.0:
                self._recent = (t - self._t_prev) / (now - self._wall_prev)
                self._t_prev, self._wall_prev = t, now
            extra = (f"{extra} last {self._recent:.2f}x, target "
                     f"{self._target:g}x").strip()
        self._update(t, extra)

    def done(self) -> None:
        if self._line is not None:
            self._line.done()


def seed_random_sources(diagram, context, seed: int) -> None:
    """Seed every `RandomSource` of `diagram` (depth first, in the order
    the systems were added) with the next draw of RandomGenerator(seed),
    and randomize nothing else.  Diagram.SetRandomContext would do the
    same for the sources, but it also lets every other system draw from
    the same generator: a discrete LinearSystem takes 2 n + 4 draws even
    with no random state configured, so a block added before the person
    (the robot's velocity filter) changed the person's path and the
    mocap's noise on the same seed.  Here a source's stream depends only
    on the sources before it."""
    generator = RandomGenerator(int(seed))

    def visit(system, ctx):
        if isinstance(system, Diagram):
            for sub in system.GetSystems():
                visit(sub, sub.GetMyMutableContextFromRoot(context))
        elif isinstance(system, RandomSource):
            system.SetRandomContext(ctx, generator)

    visit(diagram, context)


def make_simulator(diagram, scenario, config: Optional[SimulatorConfig],
                   live: bool, seed: Optional[int]) -> Simulator:
    """The Simulator of `diagram` with `config` (default the scenario's
    SimulatorConfig; its real-time rate visualization.realtime_rate live,
    else none) and every random source seeded (seed, default the
    scenario's)."""
    simulator = Simulator(diagram)
    cfg = copy.copy(config if config is not None else scenario.simulator)
    cfg.target_realtime_rate = (float(scenario.visualization.realtime_rate)
                                if live else 0.0)
    ApplySimulatorConfig(cfg, simulator)
    seed_random_sources(diagram, simulator.get_mutable_context(),
                        scenario.seed if seed is None else seed)
    return simulator


def run_simulation(diagram, scenario, *, meshcat=None, live: bool = False,
                   progress=False, html=None,
                   controls: Optional[LiveControls] = None,
                   on_start: Optional[Callable] = None,
                   on_chunk: Optional[Callable] = None,
                   seed: Optional[int] = None, chunk_s: Optional[float] = None,
                   config: Optional[SimulatorConfig] = None,
                   label: Optional[str] = None,
                   status_text: Optional[Callable] = None,
                   finished: Optional[Callable] = None) -> RunRecord:
    """Run `diagram` for scenario.duration_s (module doc).  `progress`: a
    bool (our ProgressLine) or a callable(t, extra) of the caller's;
    status_text(context) -> str is shown on the progress line;
    on_start(context) runs after Initialize, on_chunk(t, context) after
    every chunk; finished(context) -> True after a chunk ends the run
    there, completed (the job is done before its time limit)."""
    simulator = make_simulator(diagram, scenario, config, live, seed)
    context = simulator.get_mutable_context()
    session = (LiveSession(controls, meshcat)
               if live and controls is not None else _NoSession())
    session.prepare(context)
    replay = Replay(meshcat, scenario, live, html)
    duration = float(scenario.duration_s)
    clock = _Progress(progress, duration, label or diagram.get_name(),
                      finished is not None,
                      simulator.get_target_realtime_rate() if live else None)
    status, signum, error = COMPLETED, None, None
    wall0, cpu0 = time.perf_counter(), time.process_time()
    with _Signals():
        try:
            simulator.Initialize()
            if on_start is not None:
                on_start(context)
            session.start(context)
            for t in chunk_times(duration, chunk_s or (
                    LIVE_CHUNK_S if live else CHUNK_S)):
                simulator.AdvanceTo(t)
                if on_chunk is not None:
                    on_chunk(t, context)
                clock.update(t, status_text(context) if status_text else "")
                if finished is not None and finished(context):
                    break
                if session.poll(t, context):
                    status = STOPPED
                    break
        except _Interrupt as e:
            status, signum = INTERRUPTED, e.signum
        except KeyboardInterrupt:
            status, signum = INTERRUPTED, int(signal.SIGINT)
        except Exception as e:   # noqa: BLE001 - reported in the status
            status, error = one_line(e), e
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    clock.done()
    session.close()
    replay.finish()
    session.report_end(context, status)
    return RunRecord(simulator=simulator, context=context, wall_s=wall,
                     sim_s=float(context.get_time()), status=status,
                     cpu_s=cpu, signal=signum, error=error,
                     controls_log=session.log)


def measure(record: RunRecord, compute: Callable[[], dict]) -> dict:
    """compute() -> metrics, plus the record's fields (status, signal,
    controls).  When a run ended early and its partial logs cannot be
    measured, the metrics say so ("metrics_error") instead of failing."""
    try:
        metrics = compute()
    except Exception as e:   # noqa: BLE001
        if record.status == COMPLETED:
            raise
        metrics = {"metrics_error": one_line(e)[len("failed: "):]}
    metrics.setdefault("sim_time_s", record.sim_s)
    metrics.update(record.fields())
    return metrics


def measure_series(record: RunRecord, compute: Callable[[], tuple]) -> tuple:
    """`measure` for a compute() -> (metrics, series): returns (metrics,
    series), series {} when the partial run could not be measured."""
    series = {}

    def metrics_only():
        metrics, s = compute()
        series.update(s)
        return metrics

    return measure(record, metrics_only), series
