"""The explorer: its computation (no browser), and the page driven by Playwright in
Debian's headless Chromium across the onset of instability found by the stability
package. The browser test saves ``test-artifacts/explorer.png``.

Without Chromium or Playwright the browser test skips locally, and fails under CI=true.
"""

from __future__ import annotations

import os
import socket
import statistics
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from brakevib.explorer import CONTROLS, evaluate, parse_inputs
from brakevib.stability import BrakeProblem, critical_value

ROOT = Path(__file__).resolve().parents[1]
ARTIFACTS = ROOT / "test-artifacts"
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--headless", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]  # fmt: skip
SPEED = 5.0
"""Braking speed of the test [km/h]: low, where Table 1 loses stability near 11 kN."""


def defaults() -> dict[str, float]:
    return {c.name: c.default for c in CONTROLS}


@pytest.fixture(scope="module")
def critical_pressure() -> float:
    onset = critical_value(BrakeProblem(), "pressure", 1000, 100_000, fixed={"speed": SPEED})
    assert onset.unstable_side == "above"
    return onset.critical_value


# -- the computation behind one update -------------------------------------------------


def test_verdict_flips_at_the_critical_pressure(critical_pressure):
    assert 10_000 < critical_pressure < 12_500  # MODEL.md: about 11 kN at low speed
    below = evaluate(defaults() | {"speed": SPEED, "pressure": 0.9 * critical_pressure, "duration": 0.05})
    above = evaluate(defaults() | {"speed": SPEED, "pressure": 1.1 * critical_pressure, "duration": 0.05})
    assert below.modes.stable and "STABLE" in below.verdict and "UNSTABLE" not in below.verdict
    assert not above.modes.stable and "UNSTABLE" in above.verdict
    assert above.onset.critical_value == pytest.approx(critical_pressure, rel=1e-6)
    # the disc's static deflection -2 mu0 p / k2x grows with the pressure (MODEL.md)
    assert above.run["x2"].values.mean() < below.run["x2"].values.mean() < 0


def test_bad_input_is_a_message_per_field():
    values, errors = parse_inputs({"pressure": "lots", "speed": "4 kN", "mu_s": "0.5"})
    assert len(errors) == 2
    assert "brake force p" in errors[0] and "lots" in errors[0]
    assert "braking speed v" in errors[1] and "wrong unit" in errors[1]
    values, errors = parse_inputs({"pressure": "12 kN", "speed": "11 m/s"})
    assert not errors and values["pressure"] == 12_000 and values["speed"] == pytest.approx(39.6)


def test_busy_port_is_a_one_line_error():
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        command = [sys.executable, "-c", "from brakevib.cli.main import run; run()", "explore", "--port", str(port),
                   "--no-browser"]  # fmt: skip
        result = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and f"cannot listen on 127.0.0.1:{port}" in result.stderr


# -- the page in a browser -------------------------------------------------------------


@pytest.fixture
def playwright_api():
    """Playwright's sync API, or a skip (a failure under CI) naming what is missing."""
    problems = []
    if not Path(CHROMIUM).exists():
        problems.append(f"{CHROMIUM} is missing (apt-get install chromium)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        problems.append("the playwright package is missing (pip install -e '.[test]')")
        sync_playwright = None
    if problems:
        reason = "the browser test cannot run: " + "; ".join(problems)
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(reason)
        pytest.skip(reason)
    return sync_playwright


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def explorer_url():
    port = _free_port()
    log = ARTIFACTS / "explorer-server.log"
    ARTIFACTS.mkdir(exist_ok=True)
    with open(log, "w") as out:
        # the console script's entry point (``python -m brakevib.cli.main`` would register
        # the commands on a second copy of the click group)
        command = [sys.executable, "-c", "from brakevib.cli.main import run; run()", "explore", "--port", str(port),
                   "--no-browser"]  # fmt: skip
        proc = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}/"
    try:
        deadline = time.monotonic() + 120  # a fresh clone compiles the model first
        while True:
            if proc.poll() is not None:
                pytest.fail(f"the explorer exited with status {proc.returncode}: {log.read_text()[-2000:]}")
            try:
                with urllib.request.urlopen(url, timeout=2) as response:
                    if response.status == 200:
                        break
            except OSError:
                pass
            if time.monotonic() > deadline:
                pytest.fail(f"the explorer did not answer on {url}: {log.read_text()[-2000:]}")
            time.sleep(0.2)
        yield url, proc
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()


MODEL = "(name) => Bokeh.documents[0].get_model_by_name(name)"


def _text(page, name: str) -> str:
    """The text the page shows for the Div ``name`` (as rendered, not the model's)."""
    return page.locator(f".explorer-{name.replace('_', '-')} .bk-clearfix").inner_text()


def _set_field(page, name: str, value: str) -> float:
    """Type ``value`` into a field and press Enter; the seconds until the page has
    redrawn (the status line of the next update arrived), measured in the page."""
    count = page.evaluate(f"() => ({MODEL})('status').text")
    page.evaluate(f"""() => {{
        const status = ({MODEL})('status');
        window.__done = null;
        status.connect(status.properties.text.change, () => {{ window.__done = performance.now(); }});
    }}""")
    field = page.locator(f".bk-TextInput input").nth([c.name for c in CONTROLS].index(name))
    field.fill(value)
    page.evaluate("() => { window.__start = performance.now(); }")
    field.press("Enter")
    page.wait_for_function("() => window.__done !== null", timeout=10_000)
    assert page.evaluate(f"() => ({MODEL})('status').text") != count
    return page.evaluate("() => (window.__done - window.__start) / 1000")


def _x2(page) -> np.ndarray:
    return np.array(page.evaluate(f"() => Array.from(({MODEL})('time_source').data.x2)"))


def test_explorer_across_the_onset(playwright_api, explorer_url, critical_pressure):
    url, server = explorer_url
    below, above = 0.8 * critical_pressure, 1.25 * critical_pressure
    with playwright_api() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport={"width": 1560, "height": 1180})
            page.goto(url)
            ready = f"() => window.Bokeh && Bokeh.documents.length && ({MODEL})('verdict')?.text"
            page.wait_for_function(ready, timeout=30_000)
            latencies = [_set_field(page, "speed", f"{SPEED:g}")]

            latencies.append(_set_field(page, "pressure", f"{below:.0f}"))
            verdict_below = _text(page, "verdict")
            assert "STABLE" in verdict_below and "UNSTABLE" not in verdict_below
            assert f"{critical_pressure:.0f} N" in _text(page, "onset")
            assert "UNSTABLE" not in _text(page, "modes")
            x2_below = _x2(page)
            plot_below = page.locator(".explorer-time-response").screenshot()
            map_below = page.locator(".explorer-stability-map").screenshot()

            latencies.append(_set_field(page, "pressure", f"{above:.0f}"))
            verdict_above = _text(page, "verdict")
            assert "UNSTABLE" in verdict_above
            x2_above = _x2(page)
            # more pressure drags the disc further: the static deflection -2 mu0 p / k2x
            assert x2_above.size == x2_below.size and x2_above.mean() < 1.2 * x2_below.mean()
            assert page.locator(".explorer-time-response").screenshot() != plot_below
            assert page.locator(".explorer-stability-map").screenshot() != map_below  # the point moved
            assert _text(page, "modes").count("UNSTABLE") == 1  # one mode, the disc's at 276 Hz

            # bad input: a message in the page, the server lives on, the plots stay
            page.locator(".bk-TextInput input").first.fill("a lot")
            page.locator(".bk-TextInput input").first.press("Enter")
            page.wait_for_function(f"() => ({MODEL})('message').text.includes('cannot read')", timeout=10_000)
            assert server.poll() is None
            assert np.array_equal(_x2(page), x2_above)
            ARTIFACTS.mkdir(exist_ok=True)
            page.screenshot(path=str(ARTIFACTS / "explorer-bad-input.png"), clip={"x": 0, "y": 0, "width": 340,
                                                                                  "height": 1180})  # fmt: skip
            latencies.append(_set_field(page, "pressure", f"{above:.0f}"))
            assert _text(page, "message") == "" and "UNSTABLE" in _text(page, "verdict")

            page.wait_for_timeout(300)  # let the canvases finish drawing
            ARTIFACTS.mkdir(exist_ok=True)
            page.screenshot(path=str(ARTIFACTS / "explorer.png"), full_page=True)
        finally:
            browser.close()
    print(f"update latency in the browser: {', '.join(f'{t * 1e3:.0f} ms' for t in latencies)}")
    assert statistics.median(latencies) < 1.0, latencies
    assert server.poll() is None
