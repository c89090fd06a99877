"""`drake-handover run scenarios/handover.yaml` as a user types it: a short
smoke run (CI) that writes every output, and bad input answered by exit
status 2 and one line on stderr."""

import json
import socket
import subprocess
import sys

import pytest

from conftest import SCENARIOS

HANDOVER = str(SCENARIOS / "handover.yaml")


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "drake_handover.cli", *args],
                          capture_output=True, text=True, cwd=cwd,
                          timeout=300)


def test_smoke_run_writes_metrics_fig5_and_replay(tmp_path):
    out = tmp_path / "smoke"
    proc = _cli("run", HANDOVER, "--out", str(out), "--scenario_text",
                "{duration_s: 0.6}")
    assert proc.returncode == 0, proc.stderr
    m = json.loads((out / "metrics.json").read_text())
    for key in ("success", "transition_count", "false_transitions",
                "detection_delay_s", "slip_m", "place_error_m", "dropped",
                "qp_failures", "real_time_factor"):
        assert key in m
    # 0.6 s: the person is still far away, nothing may have switched.
    assert m["transition_count"] == 0 and m["success"] is False
    assert (out / "fig5.png").stat().st_size > 10_000
    assert (out / "replay.html").stat().st_size > 100_000
    # The progress line (stderr) and the summary: the last lines printed.
    assert "handover:" in proc.stderr
    tail = proc.stdout.strip().splitlines()
    assert any(line.startswith("--- handover (seed 0)") for line in tail)
    assert tail[-1].strip().startswith("replay_html:")


def test_default_out_is_results_scenario_name(tmp_path):
    proc = _cli("run", HANDOVER, "--quiet", "--scenario_text",
                "{duration_s: 0.05}", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "results" / "handover" / "metrics.json").exists()


@pytest.fixture
def busy_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("localhost", 0))
        s.listen(1)
        yield s.getsockname()[1]


def _bad_scenario(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("kind: handover\nhandover:\n  close_duration_s: -0.5\n")
    return str(path)


@pytest.mark.parametrize("case", ["bad_scenario", "unwritable_out",
                                  "port_in_use"])
def test_bad_input_exits_2_with_one_line(case, tmp_path, busy_port):
    out = tmp_path / "out"
    if case == "bad_scenario":
        args = ["run", _bad_scenario(tmp_path), "--out", str(out)]
        expect = ("handover.close_duration_s = -0.5 is out of range; "
                  "allowed: (0, inf]")
    elif case == "unwritable_out":
        blocker = tmp_path / "a_file"
        blocker.write_text("")
        out = blocker / "out"
        args = ["run", HANDOVER, "--out", str(out)]
        expect = "is not a writable folder"
    else:
        args = ["run", HANDOVER, "--out", str(out), "--meshcat",
                "--meshcat_port", str(busy_port)]
        expect = f"--meshcat_port {busy_port} is already in use"
    proc = _cli(*args)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert expect in lines[0]
    assert "Traceback" not in proc.stderr
    assert not (out / "metrics.json").exists()
