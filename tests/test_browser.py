"""Meshcat's live controls clicked in a real browser (issue 12, item 4).

A live hand-over runs in a subprocess (`drake-handover run ... --meshcat`);
headless Chromium (Debian's chromium + chromium-driver, through Selenium)
opens its URL, waits until the page shows the run's controls (they arrive
over the websocket), clicks "Push box", moves the delta_p slider and clicks
"Stop".  metrics.json then shows the push (count and the box's velocity
change over it), the slider's value as the selector's entry threshold, and
a run that ended early.  With DRAKE_HANDOVER_SCREENSHOT=FILE the live view
is saved there (docs/meshcat_live.png is made so)."""

import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

webdriver = pytest.importorskip(
    "selenium.webdriver", reason="selenium is not installed (the 'test' extra)")
from selenium.common.exceptions import (  # noqa: E402
    ElementNotInteractableException, StaleElementReferenceException)
from selenium.webdriver.common.action_chains import ActionChains  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.common.keys import Keys  # noqa: E402
from selenium.webdriver.support import expected_conditions as ec  # noqa: E402
from selenium.webdriver.support.ui import WebDriverWait  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium")
CHROMEDRIVER = shutil.which("chromedriver")
pytestmark = pytest.mark.skipif(
    CHROMIUM is None or CHROMEDRIVER is None,
    reason="needs Debian's chromium and chromium-driver "
           "(apt-get install chromium chromium-driver); "
           f"found chromium={CHROMIUM}, chromedriver={CHROMEDRIVER}")

DURATION_S = 6.0
#: A tenth of real time: a minute of wall time for the clicks.  The run
#: does not wait for the browser, and headless Chromium's software WebGL
#: makes each WebDriver command take seconds on a busy machine.
REALTIME_RATE = 0.1
TIMEOUT_S = 120


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def live_run(tmp_path):
    """(Meshcat URL, out dir, process) of a live hand-over."""
    out = tmp_path / "out"
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONUNBUFFERED="1",
               PYTHONPATH=os.pathsep.join(
                   [str(REPO), *filter(None, [os.environ.get("PYTHONPATH")])]))
    proc = subprocess.Popen(
        [sys.executable, "-m", "drake_handover.cli", "run",
         str(REPO / "scenarios" / "handover.yaml"), "--meshcat",
         "--meshcat_port", str(_free_port()), "--quiet",
         "--scenario_text", f"{{duration_s: {DURATION_S}, visualization: "
                            f"{{realtime_rate: {REALTIME_RATE}}}}}",
         "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        env=env, cwd=tmp_path, start_new_session=True)
    try:
        url, lines = None, []
        deadline = time.monotonic() + TIMEOUT_S
        while url is None and time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            lines.append(line)
            match = re.search(r"Meshcat is listening at (http://\S+)", line)
            url = match and match.group(1)
        assert url, "no Meshcat URL from the run:\n" + "".join(lines)
        yield url, out, proc
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)


@pytest.fixture
def browser(tmp_path):
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless", "--no-sandbox", "--disable-gpu",
                 "--disable-quic", "--no-first-run",
                 "--disable-background-networking",
                 "--disable-component-update", "--disable-sync",
                 "--window-size=960,600",
                 f"--user-data-dir={tmp_path / 'chromium'}"):
        options.add_argument(flag)
    driver = webdriver.Chrome(
        service=webdriver.ChromeService(executable_path=CHROMEDRIVER),
        options=options)
    driver.set_page_load_timeout(TIMEOUT_S)
    try:
        yield driver
    finally:
        driver.quit()


def _control(driver, name):
    """The <li> of Meshcat's control `name` (a button or a slider)."""
    xpath = (f"//li[contains(@class, 'cr')][.//span[@class='property-name'"
             f" and normalize-space(text())='{name}']]")
    return WebDriverWait(driver, TIMEOUT_S).until(
        ec.presence_of_element_located((By.XPATH, xpath)))


T0 = time.monotonic()


def _log(what):
    print(f"{time.monotonic() - T0:6.1f} s  {what}", flush=True)


def _retry(action, timeout=30.0):
    """Run `action` (which finds its elements afresh) until the page holds
    still: Meshcat rebuilds its control panel when the scene tree grows."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            return action()
        except (StaleElementReferenceException,
                ElementNotInteractableException) as e:
            _log(f"retry: {type(e).__name__}")
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)


def _open_controls(driver):
    opener = driver.find_element(By.CSS_SELECTOR, ".dg.main .close-button")
    if "Open" in opener.text:
        opener.click()
    _control(driver, "Push box").find_element(
        By.CSS_SELECTOR, ".property-name").is_displayed()


def _click(driver, name):
    _control(driver, name).click()


def _move_slider(driver, name, fraction):
    """Click the slider's bar at `fraction` of its width; returns the value
    the page then shows (and sent to the run)."""
    bar = _control(driver, name).find_element(By.CSS_SELECTOR, ".slider")
    ActionChains(driver).move_to_element_with_offset(
        bar, int((fraction - 0.5) * bar.size["width"]), 0).click().perform()
    box = _control(driver, name).find_element(By.CSS_SELECTOR, "input")
    box.send_keys(Keys.TAB)  # the displayed value is the one sent
    return float(box.get_attribute("value"))


def test_push_slider_and_stop_from_a_browser(live_run, browser):
    url, out, proc = live_run
    browser.get(url)
    # The controls are sent over the websocket once the run has built its
    # diagram: their presence means the browser is connected.
    _control(browser, "Push box")
    _log('_control(browser, "Push box")')
    _retry(lambda: _open_controls(browser))
    _log('_retry(lambda: _open_controls(')
    shot = os.environ.get("DRAKE_HANDOVER_SCREENSHOT")
    if shot:
        time.sleep(2.0)  # a few frames of the live view
        browser.save_screenshot(shot)
    _retry(lambda: _click(browser, "Push box"))
    _log('_retry(lambda: _click(browser,')
    # 30% of the bar: delta_p = 0.5 + 0.3 * (0.9999 - 0.5).
    shown = _retry(lambda: _move_slider(browser, "delta_p", 0.3))
    assert 0.55 < shown < 0.75
    _log('assert 0.55 < shown < 0.75')
    # Let the run poll the slider and finish the push (0.3 s simulated, 3 s
    # at a tenth of real time) before stopping it.
    time.sleep(0.3 / REALTIME_RATE + 1.5)
    assert proc.poll() is None, "the run ended before Stop was clicked"
    _retry(lambda: _click(browser, "Stop"))
    _log('_retry(lambda: _click(browser,')
    assert proc.wait(timeout=TIMEOUT_S) == 0, proc.stdout.read()

    metrics = json.loads((out / "metrics.json").read_text())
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
