"""Meshcat: the live view on localhost and the self-contained replay
(issue 3, parts 5 and 6)."""

import base64
import os
import queue
import re
import shutil
import signal
import socket
import struct
import subprocess
import sys
import threading
import urllib.request

import pytest
import yaml

from pydrake.systems.analysis import Simulator

from drake_handover.results import RunOptions
from drake_handover.scenario import load_scenario
from drake_handover.chains.station import make_local_meshcat
from drake_handover.jobs.world import build_world_job, run

CHROMIUM = shutil.which("chromium") or (
    "/usr/bin/chromium" if shutil.os.path.exists("/usr/bin/chromium")
    else None)


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


def _scenario(**top):
    return load_scenario(scenario_text=yaml.safe_dump(
        {"kind": "world", "duration_s": 0.5, **top}))


def test_live_meshcat_on_a_free_localhost_port_serves_the_page():
    port = _free_port()
    meshcat = make_local_meshcat(port)
    assert meshcat.port() == port
    url = meshcat.web_url()
    assert url.startswith("http://localhost:")
    diagram, world = build_world_job(_scenario(), meshcat)
    assert world.visualizer is not None and world.overlays is not None
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.5)
    with urllib.request.urlopen(url, timeout=10) as response:
        assert response.status == 200
        page = response.read().decode("utf-8", "replace")
    assert "meshcat" in page.lower()
    # The scene holds the arms, the box and the overlays.
    assert meshcat.HasPath("/drake/illustration/left_arm")
    assert meshcat.HasPath("/drake/illustration/box")
    assert meshcat.HasPath("/overlays/grab_left")
    assert meshcat.HasPath("/overlays/mocap_left/occluded")
    assert meshcat.HasPath("/overlays/place_target")


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    out = tmp_path_factory.mktemp("replay")
    html = out / "world.html"
    metrics = run(_scenario(), RunOptions(out_dir=out, html=html,
                                          progress=False))
    return html, metrics


def test_replay_html_is_written_and_self_contained(replay):
    html, metrics = replay
    assert metrics["html"] == str(html)
    text = html.read_text()
    assert len(text) > 10_000
    assert "<script src" not in re.sub(r"\s+", " ", text).lower()
    # The embedded Meshcat commands (base64 msgpack) include the recorded
    # animation, with tracks for the box, the arms and the overlays.
    commands = [base64.b64decode(m) for m in
                re.findall(r'base64,([A-Za-z0-9+/=]+)"', text)]
    animations = [c for c in commands if b"set_animation" in c]
    assert len(animations) == 1
    for path in (b"/drake/illustration/box", b"/drake/illustration/left_arm",
                 b"/overlays/mocap_left", b"/drake/illustration/hands"):
        assert path in animations[0], path


@pytest.mark.skipif(CHROMIUM is None,
                    reason="chromium is not installed (CI installs Debian's "
                           "chromium; apt-get install chromium)")
def test_replay_opens_in_headless_chromium(replay, tmp_path):
    html, _ = replay
    proc = subprocess.run(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
         "--disable-background-networking", f"--user-data-dir={tmp_path}",
         "--virtual-time-budget=3000", "--dump-dom", html.as_uri()],
        capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    dom = proc.stdout
    assert "<title>Drake MeshCat</title>" in dom
    # three.js created its WebGL canvas: the viewer ran, offline.
    assert re.search(r"<canvas[^>]*data-engine=\"three\.js", dom), dom[:2000]


def _visible(meshcat, path) -> bool:
    packed = meshcat._GetPackedProperty(path, "visible")
    assert packed.endswith((b"\xc2", b"\xc3")), packed   # msgpack false/true
    return packed.endswith(b"\xc3")


def _translation(meshcat, path):
    packed = meshcat._GetPackedTransform(path)
    body = packed.split(b"matrix\xdc\x00\x10", 1)[1]
    values = [struct.unpack(">d", body[9 * i + 1:9 * i + 9])[0]
              for i in range(16)]                  # 0xcb + float64, column-major
    return values[12:15]


def test_overlays_grey_while_occluded_and_keep_the_last_valid_point():
    from pydrake.geometry import Rgba
    from drake_handover.systems.overlays import EstimatedPoint, MeshcatOverlays
    meshcat = make_local_meshcat()
    overlays = MeshcatOverlays(
        meshcat, points=[EstimatedPoint("est", Rgba(1, 0.5, 0, 1))],
        positions=[("hand", 0.05, Rgba(1, 1, 1, 1), [0.2, 0.0, 0.0])])
    context = overlays.CreateDefaultContext()
    overlays.GetInputPort("positions").FixValue(context, [1.0, 2.0, 3.0])
    overlays.GetInputPort("estimates").FixValue(context, [0.1, 0.2, 0.3])
    overlays.GetInputPort("valid").FixValue(context, [1.0])
    overlays.ForcedPublish(context)
    assert _visible(meshcat, "/overlays/est/valid")
    assert not _visible(meshcat, "/overlays/est/occluded")
    assert _translation(meshcat, "/overlays/est") == pytest.approx(
        [0.1, 0.2, 0.3])
    assert _translation(meshcat, "/overlays/hand") == pytest.approx(
        [1.0, 2.0, 3.0])
    assert _translation(meshcat, "/overlays/hand/shape") == pytest.approx(
        [0.2, 0.0, 0.0])
    # Occluded: the grey sphere shows, at the last valid estimate.
    overlays.GetInputPort("estimates").FixValue(context, [9.0, 9.0, 9.0])
    overlays.GetInputPort("valid").FixValue(context, [0.0])
    overlays.ForcedPublish(context)
    assert not _visible(meshcat, "/overlays/est/valid")
    assert _visible(meshcat, "/overlays/est/occluded")
    assert _translation(meshcat, "/overlays/est") == pytest.approx(
        [0.1, 0.2, 0.3])
    # A NaN estimate counts as missing too.
    overlays.GetInputPort("estimates").FixValue(context,
                                               [float("nan"), 0.0, 0.0])
    overlays.GetInputPort("valid").FixValue(context, [1.0])
    overlays.ForcedPublish(context)
    assert _visible(meshcat, "/overlays/est/occluded")


def _cli(*args, cwd):
    env = dict(os.environ, PYTHONUNBUFFERED="1", MPLBACKEND="Agg")
    return subprocess.Popen(
        [sys.executable, "-m", "drake_handover.cli", *args],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        env=env, cwd=cwd)


def _wait_for_line(proc, pattern, timeout=300):
    """The first stdout line of `proc` matching `pattern` (a reader thread,
    so a silent process fails the test instead of hanging it)."""
    lines, seen = queue.Queue(), []
    threading.Thread(target=lambda: [lines.put(x) for x in proc.stdout]
                     + [lines.put(None)], daemon=True).start()
    while True:
        try:
            line = lines.get(timeout=timeout)
        except queue.Empty:
            proc.kill()
            pytest.fail("no line matching %r:\n%s" % (pattern, "".join(seen)))
        if line is None:
            pytest.fail("the run ended without %r:\n%s"
                        % (pattern, "".join(seen)))
        seen.append(line)
        if re.search(pattern, line):
            return line


def test_live_run_serves_after_the_simulation_until_sigint(tmp_path):
    """The page stays up after the run, metrics.json already written, until
    SIGINT (issue 21, item 3); the exit status is the run's."""
    out = tmp_path / "out"
    proc = _cli("run", "world", "--meshcat", "--meshcat_port",
                str(_free_port()), "--quiet", "--out", str(out),
                "--scenario_text", "{duration_s: 0.2}", cwd=tmp_path)
    try:
        line = _wait_for_line(proc, r"Meshcat keeps serving")
        url = re.search(r"(http://\S+)", line).group(1)
        assert (out / "metrics.json").exists()
        assert '"status": "completed"' in (out / "metrics.json").read_text()
        with urllib.request.urlopen(url, timeout=30) as response:
            assert response.status == 200
        assert proc.poll() is None
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=120) == 0
    finally:
        if proc.poll() is None:
            proc.kill()


def test_exit_when_done_ends_a_live_run_with_the_simulation(tmp_path):
    out = tmp_path / "out"
    proc = _cli("run", "world", "--meshcat", "--exit_when_done", "--quiet",
                "--out", str(out), "--scenario_text", "{duration_s: 0.2}",
                cwd=tmp_path)
    try:
        text = proc.communicate(timeout=300)[0]
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, text
    assert "keeps serving" not in text
    assert (out / "metrics.json").exists()
