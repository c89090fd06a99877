"""Meshcat's live controls clicked in a real browser (issue 12, item 4;
issue 21, items 3 and 8).

A live hand-over runs in a subprocess (`drake-handover run ... --meshcat`);
headless Chromium (Debian's chromium + chromium-driver, through Selenium)
opens its URL, clicks "Push box", moves the delta_p slider and clicks
"Stop"; the page then keeps serving, with the run's recording as its
animation, until its "Close" button is clicked.  metrics.json shows the
push (count and the box's velocity change over it), the slider's value as
the selector's entry threshold, and a run that ended early.

Every wait is on state, not on the clock: the page's (the controls are in
its DOM, the panel is open, the page was not reloaded) and the run's (it
prints a `live: ...` line for each control it applied, and one when it
serves after the simulation).  The simulation is long (it ends only by
Stop), so a slow browser cannot race it.  Why elements went stale before:
the run deleted its controls when its simulation ended: a 6 s run at a
tenth of real time was outlived by the WebDriver commands, each of which
waits for the page's main thread, busy drawing 32 frames per simulated
second in software on a loaded machine.  The page also reloads itself
whenever its websocket reconnects; each action here finds its elements
afresh and reopens the panel after a reload.

With DRAKE_HANDOVER_SCREENSHOT=FILE the live view is saved there
(docs/meshcat_live.png is made so)."""

import json
import os
import queue
import re
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

import pytest

webdriver = pytest.importorskip(
    "selenium.webdriver", reason="selenium is not installed (the 'test' extra)")
from selenium.common.exceptions import (  # noqa: E402
    ElementClickInterceptedException, ElementNotInteractableException,
    JavascriptException, StaleElementReferenceException)
from selenium.webdriver.common.action_chains import ActionChains  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.common.keys import Keys  # noqa: E402
from selenium.webdriver.support.ui import WebDriverWait  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium")
CHROMEDRIVER = shutil.which("chromedriver")
pytestmark = pytest.mark.skipif(
    CHROMIUM is None or CHROMEDRIVER is None,
    reason="needs Debian's chromium and chromium-driver "
           "(apt-get install chromium chromium-driver); "
           f"found chromium={CHROMIUM}, chromedriver={CHROMEDRIVER}")

#: The simulation lasts until Stop: its time limit (and the hand-over's
#: own end, end_after_retreat_s) are far beyond the clicks.
DURATION_S = 30.0
#: A tenth of real time: the run sleeps most of the time, and the push
#: (0.3 s simulated) lasts 3 s of wall time.
REALTIME_RATE = 0.1
#: Four frames per simulated second, 0.4 per wall second: headless
#: Chromium draws every frame in software on the page's main thread, which
#: every WebDriver command waits for; at the default 32 frames per simulated
#: second a loaded machine made each command take seconds to minutes.
PUBLISH_PERIOD_S = 0.25
#: The longest wait for one state (page or run); generous for a machine
#: whose every core is busy.  Nothing is asserted about how long it takes.
TIMEOUT_S = 240
#: The run's line once the simulation is over and the page serves on.
SERVING = re.compile(r"Meshcat keeps serving")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Run:
    """A `drake-handover run` subprocess and its stdout, read by a thread
    so the test can wait for a line."""

    def __init__(self, args, cwd):
        env = dict(os.environ, MPLBACKEND="Agg", PYTHONUNBUFFERED="1",
                   PYTHONPATH=os.pathsep.join(
                       [str(REPO),
                        *filter(None, [os.environ.get("PYTHONPATH")])]))
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "drake_handover.cli", *args],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            env=env, cwd=cwd, start_new_session=True)
        self.lines = []
        self._new = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.proc.stdout:
            self._new.put(line)
        self._new.put(None)

    def wait_for(self, pattern, timeout=TIMEOUT_S, after=0):
        """The first match of `pattern` in a line after the first `after`
        lines (waiting for it); fails with the output so far."""
        pattern = re.compile(pattern)
        deadline = time.monotonic() + timeout
        i = after
        while True:
            while i < len(self.lines):
                match = pattern.search(self.lines[i])
                if match:
                    return match
                i += 1
            try:
                line = self._new.get(timeout=max(
                    0.0, min(1.0, deadline - time.monotonic())))
            except queue.Empty:
                line = ""
            if line is None:
                pytest.fail(f"the run ended (status {self.proc.wait()}) "
                            f"without {pattern.pattern!r}:\n"
                            + "".join(self.lines))
            if line:
                self.lines.append(line)
            elif time.monotonic() > deadline:
                pytest.fail(f"no {pattern.pattern!r} from the run in "
                            f"{timeout} s:\n" + "".join(self.lines))

    def stop(self):
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGKILL)
        self.proc.wait(timeout=30)


@pytest.fixture
def live_run(tmp_path):
    """(Run, out dir) of a live hand-over that lasts until Stop."""
    out = tmp_path / "out"
    run = Run(["run", str(REPO / "scenarios" / "handover.yaml"),
               "--meshcat", "--meshcat_port", str(_free_port()), "--quiet",
               "--scenario_text",
               f"{{duration_s: {DURATION_S}, visualization: "
               f"{{realtime_rate: {REALTIME_RATE}, publish_period_s: "
               f"{PUBLISH_PERIOD_S}}}, handover: "
               f"{{end_after_retreat_s: {DURATION_S}}}}}",
               "--out", str(out)], cwd=tmp_path)
    try:
        yield run, out
    finally:
        run.stop()


@pytest.fixture
def browser(tmp_path):
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless", "--no-sandbox", "--disable-gpu",
                 "--disable-quic", "--no-first-run",
                 "--disable-background-networking",
                 "--disable-component-update", "--disable-sync",
                 "--window-size=800,500",
                 f"--user-data-dir={tmp_path / 'chromium'}"):
        options.add_argument(flag)
    driver = webdriver.Chrome(
        service=webdriver.ChromeService(executable_path=CHROMEDRIVER),
        options=options)
    driver.set_page_load_timeout(TIMEOUT_S)
    driver.set_script_timeout(TIMEOUT_S)
    try:
        yield driver
    finally:
        driver.quit()


T0 = time.monotonic()


def _log(what):
    print(f"{time.monotonic() - T0:6.1f} s  {what}", flush=True)


#: What a page being rebuilt (or reloaded) raises; the action is retried.
FLAKY_DOM = (StaleElementReferenceException, ElementNotInteractableException,
             ElementClickInterceptedException, JavascriptException)


def _control_xpath(name):
    return (f"//li[contains(@class, 'cr')][.//span[@class='property-name'"
            f" and normalize-space(text())='{name}']]")


def _panel_ready(driver, name):
    """The control `name` once the page is connected and its panel open:
    reopens the panel (closed after a reload), None while not there yet."""
    try:
        if driver.execute_script(
                "return document.getElementById('status-message')"
                ".style.display === 'block'"):
            return None                      # no websocket connection (yet)
        opener = driver.find_elements(By.CSS_SELECTOR,
                                      ".dg.main .close-button")
        if opener and "Open" in opener[0].text:
            opener[0].click()
        found = driver.find_elements(By.XPATH, _control_xpath(name))
        if found and found[0].is_displayed():
            return found[0]
    except FLAKY_DOM as e:
        _log(f"page changed under us: {type(e).__name__}")
    return None


def _on_control(driver, name, action):
    """Run action(element) on the control `name`, waiting (on the page's
    state) until it is there and open, and again if the page changed."""
    deadline = time.monotonic() + TIMEOUT_S
    while True:
        element = WebDriverWait(driver, TIMEOUT_S, poll_frequency=0.5).until(
            lambda d: _panel_ready(d, name))
        try:
            return action(element)
        except FLAKY_DOM as e:
            _log(f"retry {name}: {type(e).__name__}")
            if time.monotonic() > deadline:
                raise


def _move_slider(driver, name, fraction):
    """Click the slider's bar at `fraction` of its width; returns the value
    the page then shows (and sent to the run)."""
    def action(control):
        bar = control.find_element(By.CSS_SELECTOR, ".slider")
        ActionChains(driver).move_to_element_with_offset(
            bar, int((fraction - 0.5) * bar.size["width"]), 0).click(
            ).perform()
        box = control.find_element(By.CSS_SELECTOR, "input")
        box.send_keys(Keys.TAB)  # the displayed value is the one sent
        return float(box.get_attribute("value"))
    return _on_control(driver, name, action)


def _click_until(driver, run, name, pattern):
    """Click `name` until the run reports `pattern` (a click on a page that
    reloads right then is lost); returns the match."""
    for attempt in range(3):
        mark = len(run.lines)
        _on_control(driver, name, lambda e: e.click())
        _log(f"clicked {name}")
        try:
            return run.wait_for(pattern, timeout=TIMEOUT_S / 3, after=mark)
        except pytest.fail.Exception:
            if attempt == 2 or run.proc.poll() is not None:
                raise
            _log(f"no answer to {name}; clicking again")


def test_push_slider_stop_and_close_from_a_browser(live_run, browser):
    run, out = live_run
    url = run.wait_for(r"Meshcat is listening at (http://\S+)").group(1)
    browser.get(url)
    _on_control(browser, "Push box", lambda e: None)
    _log("controls open")
    shot = os.environ.get("DRAKE_HANDOVER_SCREENSHOT")
    if shot:
        browser.save_screenshot(shot)
    _click_until(browser, run, "Push box", r"live: Push box at t = ")
    # The push lasts its duration (simulated); the run says when it ended.
    run.wait_for(r"live: push ended at t = ")
    _log("push applied")
    # 30% of the bar: delta_p = 0.5 + 0.3 * (0.9999 - 0.5).
    mark = len(run.lines)
    shown = _move_slider(browser, "delta_p", 0.3)
    assert 0.55 < shown < 0.75
    applied = float(run.wait_for(r"live: delta_p = ([0-9.]+)",
                                 after=mark).group(1))
    assert applied == pytest.approx(shown, abs=1e-4)
    _log("slider applied")
    _click_until(browser, run, "Stop", r"live: Stop at t = ")
    run.wait_for(SERVING.pattern)
    _log("serving after the run")

    # The simulation is over and measured; the page still answers, and it
    # holds the run's recording (the Animations controls) and Close.
    metrics = json.loads((out / "metrics.json").read_text())
    with urllib.request.urlopen(url, timeout=TIMEOUT_S) as response:
        assert response.status == 200
    _on_control(browser, "play", lambda e: None)
    _log("recording published")
    assert run.proc.poll() is None
    _on_control(browser, "Close", lambda e: e.click())
    assert run.proc.wait(timeout=TIMEOUT_S) == 0, "".join(run.lines)

    controls = metrics["controls"]
    assert controls["max_connections"] >= 1
    assert controls["pushes"] >= 1
    # 20 N for 0.3 s on the 1.5 kg box would be 4 m/s unresisted; the
    # hand holding it resists, but the box clearly moved.
    assert controls["push_box_dv_mps"] > 0.05
    assert controls["entry_threshold"] == pytest.approx(shown, abs=1e-4)
    assert controls["stopped"] is True
    assert metrics["status"] == "stopped"
    assert metrics["sim_time_s"] < DURATION_S
