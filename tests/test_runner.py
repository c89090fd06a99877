"""runner.run_simulation on tiny diagrams: completion, failure, signals,
the live controls, partial metrics, and metrics.json from the CLI."""

import json
import os
import signal

import numpy as np
import pytest

from pydrake.systems.framework import DiagramBuilder, LeafSystem

from drake_handover import cli
from drake_handover.runner import (LiveControls, chunk_times, measure,
                                   run_simulation)
from drake_handover.scenario import Scenario


class _Counter(LeafSystem):
    """Counts 10 ms ticks; raises `error` at its first tick at or after
    `fail_at` seconds."""

    def __init__(self, fail_at=None, error=RuntimeError("boom\nsecond line")):
        super().__init__()
        self.fail_at, self.error = fail_at, error
        self.count = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(0.01, 0.0, self._tick)
        self.DeclareStateOutputPort("count", self.count)

    def _tick(self, context, state):
        if self.fail_at is not None and context.get_time() >= self.fail_at:
            raise self.error
        state.get_mutable_vector(self.count).SetAtIndex(
            0, context.get_discrete_state(self.count).GetAtIndex(0) + 1.0)


def _diagram(**kwargs):
    builder = DiagramBuilder()
    counter = builder.AddNamedSystem("counter", _Counter(**kwargs))
    diagram = builder.Build()
    diagram.set_name("tiny")
    return diagram, counter


def _count(record, diagram):
    counter = diagram.GetSubsystemByName("counter")
    return counter.GetMyContextFromRoot(record.context).get_discrete_state(
        counter.count).GetAtIndex(0)


def test_chunk_times_end_exactly_at_the_duration():
    times = chunk_times(0.5, 0.1)
    assert len(times) == 5 and times[-1] == 0.5
    np.testing.assert_allclose(np.diff([0.0] + times), 0.1, atol=1e-12)


def test_a_run_completes_and_reports_each_chunk():
    diagram, _ = _diagram()
    seen = []
    record = run_simulation(diagram, Scenario(duration_s=0.5),
                            on_chunk=lambda t, c: seen.append(t))
    assert record.status == "completed" and record.ok
    assert record.sim_s == pytest.approx(0.5)
    assert len(seen) == 5
    # Ticks at 0, 0.01, ..., 0.49 (the one at 0.5 is the next step's).
    assert _count(record, diagram) == 50
    assert record.fields() == {"status": "completed"}


def test_a_finished_job_ends_the_run_early_completed():
    diagram, counter = _diagram()

    def finished(context):
        return _count_at(counter, context) >= 20
    record = run_simulation(diagram, Scenario(duration_s=0.5),
                            finished=finished)
    # Checked after each 0.1 s chunk: the first chunk end with 20 ticks.
    assert record.status == "completed" and record.ok
    assert record.sim_s == pytest.approx(0.2)
    assert _count(record, diagram) == 20


def _count_at(counter, context):
    return counter.GetMyContextFromRoot(context).get_discrete_state(
        counter.count).GetAtIndex(0)


def test_an_exception_inside_a_system_fails_the_run_with_one_line():
    diagram, _ = _diagram(fail_at=0.2)
    record = run_simulation(diagram, Scenario(duration_s=0.5))
    assert record.status == "failed: RuntimeError: boom second line"
    assert not record.ok
    assert record.sim_s == pytest.approx(0.2, abs=0.011)


def test_keyboard_interrupt_inside_a_system_interrupts_the_run():
    diagram, _ = _diagram(fail_at=0.3, error=KeyboardInterrupt())
    record = run_simulation(diagram, Scenario(duration_s=0.5))
    assert record.status == "interrupted"
    assert record.fields() == {"status": "interrupted", "signal": "SIGINT"}


@pytest.mark.parametrize("signum, name", [(signal.SIGINT, "SIGINT"),
                                          (signal.SIGTERM, "SIGTERM")])
def test_a_signal_mid_run_interrupts_it_and_keeps_the_partial_state(
        signum, name):
    diagram, _ = _diagram()
    previous = signal.getsignal(signum)

    def on_chunk(t, context):
        if t >= 0.2 - 1e-9:
            os.kill(os.getpid(), signum)

    record = run_simulation(diagram, Scenario(duration_s=1.0),
                            on_chunk=on_chunk)
    assert record.status == "interrupted"
    assert record.fields()["signal"] == name
    assert 0.2 - 1e-9 <= record.sim_s < 1.0
    # The partial metrics: computed from what was simulated.
    metrics = measure(record, lambda: {"ticks": _count(record, diagram)})
    assert metrics["status"] == "interrupted"
    assert metrics["ticks"] == pytest.approx(100 * record.sim_s)
    assert metrics["sim_time_s"] == record.sim_s
    # The process's own handler is back.
    assert signal.getsignal(signum) is previous


def test_partial_metrics_that_cannot_be_measured_say_so():
    diagram, _ = _diagram(fail_at=0.0)
    record = run_simulation(diagram, Scenario(duration_s=0.5))
    metrics = measure(record, lambda: {"x": [][0]})
    assert metrics["status"].startswith("failed: RuntimeError")
    assert metrics["metrics_error"].startswith("IndexError")
    # A completed run whose metrics fail is a bug: it is raised.
    ok, _ = _diagram()
    done = run_simulation(ok, Scenario(duration_s=0.1))
    with pytest.raises(IndexError):
        measure(done, lambda: {"x": [][0]})


class _FakeSource:
    """Push on the first poll, slider at 0.95, Stop on the fourth poll."""

    def __init__(self):
        self.polls, self.closed = 0, 0

    def poll(self):
        self.polls += 1
        return (1 if self.polls == 1 else 0, self.polls >= 4, 0.95)

    def close(self):
        self.closed += 1


def test_live_controls_push_set_the_threshold_and_stop():
    diagram, _ = _diagram()
    scenario = Scenario(duration_s=1.0)
    scenario.visualization.realtime_rate = 100.0
    pushes, threshold = [], {"value": 0.99}
    source = _FakeSource()
    controls = LiveControls(
        source=source, push=lambda c, on: pushes.append((c.get_time(), on)),
        push_duration_s=0.08,
        entry_threshold=lambda c: threshold["value"],
        set_entry_threshold=lambda c, v: threshold.update(value=v))
    record = run_simulation(diagram, scenario, live=True, controls=controls)
    assert record.status == "stopped" and record.ok
    # Four live chunks of 0.05 s.
    assert record.sim_s == pytest.approx(0.2)
    assert source.closed == 1
    # Off before the run, on at the first chunk, off at the first chunk
    # end 0.08 s later.
    assert pushes == [(0.0, False), (pytest.approx(0.05), True),
                      (pytest.approx(0.15), False)]
    assert threshold["value"] == 0.95
    assert record.fields()["controls"] == {
        "pushes": 1, "entry_threshold": 0.95, "stopped": True,
        "max_connections": 0, "push_box_dv_mps": None}


def _sigterm_run(scenario, options):
    """A job whose run is ended by SIGTERM at 0.2 s."""
    diagram, _ = _diagram()

    def on_chunk(t, context):
        if t >= 0.2 - 1e-9:
            os.kill(os.getpid(), signal.SIGTERM)

    record = run_simulation(diagram, scenario, on_chunk=on_chunk)
    return measure(record, lambda: {"ticks": _count(record, diagram)})


def _failing_run(scenario, options):
    raise RuntimeError("solver diverged\nat t = 1")


@pytest.mark.parametrize("run, rc, status", [
    (_sigterm_run, 143, "interrupted"),
    (_failing_run, 1, "failed: RuntimeError: solver diverged at t = 1")])
def test_cli_writes_metrics_json_when_a_run_stops_part_way(
        tmp_path, monkeypatch, capsys, run, rc, status):
    from drake_handover.jobs import paper_1d
    monkeypatch.setattr(paper_1d, "run", run)
    path = tmp_path / "s.yaml"
    path.write_text("kind: paper_1d\nduration_s: 1.0\n")
    code = cli.main(["run", str(path), "--out", str(tmp_path), "--quiet"])
    assert code == rc
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["status"] == status
    if rc == 143:
        assert metrics["signal"] == "SIGTERM"
        assert 0.2 - 1e-9 <= metrics["sim_time_s"] < 1.0
        assert metrics["ticks"] == 20
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1


def test_summary_prints_the_window_in_use_and_the_failure_reason_first():
    import io
    from types import SimpleNamespace
    from drake_handover.results import print_summary
    out = io.StringIO()
    print_summary(SimpleNamespace(kind="handover", seed=0), "out", {
        "rule": "r", "window": 134, "window_min": 15, "success": False,
        "failure_reason": "the person never let go"}, stream=out)
    lines = out.getvalue().splitlines()
    assert lines[1:3] == ["  success: False",
                          "  failure_reason: the person never let go"]
    assert "  window: 134 samples (min 15)" in lines
    assert not any("window_min" in line for line in lines)
    # Without the key, no failure_reason line.
    out = io.StringIO()
    print_summary(SimpleNamespace(kind="handover", seed=0), "out",
                  {"success": True}, stream=out)
    assert "failure_reason" not in out.getvalue()


def test_progress_line_says_the_limit_and_that_the_run_may_end_earlier():
    import io
    from drake_handover.results import ProgressLine
    out = io.StringIO()
    line = ProgressLine(15.0, "handover", stream=out, may_end_early=True)
    line.update(15.0)
    assert "(limit 15.00 s, may end earlier;" in out.getvalue()
    out = io.StringIO()
    ProgressLine(3.0, "world", stream=out).update(3.0)
    assert "3.00 / 3.00 s simulated" in out.getvalue()
