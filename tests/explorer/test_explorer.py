"""The explorer: its computation (no browser), and the page driven by Playwright in
Debian's headless Chromium across the onset of instability found by the stability
package, and through the friction laws and treatments, each checked against the stability
and simulation API. The browser test saves ``test-artifacts/explorer.png``.

Without Chromium or Playwright the browser test fails naming what is missing (``make test``
installs both: .ci/ensure-chromium).
"""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from brakevib.errors import ParameterError
from brakevib.explorer import CHOICES, CONTROLS, default_values, evaluate, parse_inputs
from brakevib.model.friction import FrictionLaw
from brakevib.simulation import simulate
from brakevib.model.brake import parameters_of
from brakevib.stability import BrakeProblem, critical_value

ROOT = Path(__file__).resolve().parents[2]
ARTIFACTS = ROOT / "test-artifacts"
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--headless", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]  # fmt: skip
SPEED = 5.0
"""Braking speed of the test [km/h]: low, where Table 1 loses stability near 11 kN."""


def defaults() -> dict[str, float | str]:
    return default_values()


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
    # read, but rejected by the model (friction must fall with speed): evaluate says why
    with pytest.raises(ParameterError, match="mu_m"):
        evaluate(defaults() | {"mu_m": 0.6})
    # friction parameters the law rejects, and a regularised law too stiff for one update
    assert parse_inputs({"friction_model": "tanh", "eps": "0"})[1] == ["eps = 0.0: must be a positive regularisation "
                                                                        "velocity in m/s"]  # fmt: skip
    assert "non-negative decay rate" in parse_inputs({"friction_law": "decaying", "delta": "-1"})[1][0]
    with pytest.raises(ParameterError, match="raise eps"):
        evaluate(defaults() | {"friction_model": "tanh", "pressure": 14_000})
    # so stiff that one update would take minutes: refused at once, not computed
    start = time.perf_counter()
    with pytest.raises(ParameterError, match="shorten the simulated time"):
        evaluate(defaults() | {"pad_stiffness": 1e16})
    assert time.perf_counter() - start < 10.0  # computing it would take minutes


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
    """Playwright's sync API, or a failure naming what is missing."""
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
        pytest.fail(reason)  # make test installs both: a missing one is a broken set-up, not a skip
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
        assert f"at http://127.0.0.1:{port}/" in log.read_text()  # the default host: this machine only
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


def _field(page, name: str):
    """The text field of the control ``name`` (the fields come in the order of CONTROLS)."""
    return page.locator(".bk-TextInput input").nth([c.name for c in CONTROLS].index(name))


def _redraw(page, act) -> float:
    """Change an input by ``act()``; the seconds until the page has redrawn (the status
    line of the next update arrived), measured in the page."""
    count = page.evaluate(f"() => ({MODEL})('status').text")
    page.evaluate(f"""() => {{
        const status = ({MODEL})('status');
        window.__done = null;
        status.connect(status.properties.text.change, () => {{ window.__done = performance.now(); }});
    }}""")
    page.evaluate("() => { window.__start = performance.now(); }")
    act()
    page.wait_for_function("() => window.__done !== null", timeout=10_000)
    assert page.evaluate(f"() => ({MODEL})('status').text") != count
    return page.evaluate("() => (window.__done - window.__start) / 1000")


def _set_field(page, name: str, value: str) -> float:
    """Type ``value`` into a field and press Enter; the seconds until the page has redrawn."""
    field = _field(page, name)
    field.fill(value)
    return _redraw(page, lambda: field.press("Enter"))


def _pick(page, name: str, value: str) -> None:
    """Pick ``value`` in the selector ``name`` (the browser's options are the labels)."""
    label = dict(next(c for c in CHOICES if c.name == name).options)[value]
    page.locator(f".explorer-{name.replace('_', '-')} select").select_option(label=label)


def _select(page, name: str, value: str) -> float:
    """Pick ``value`` in the selector ``name``; the seconds until the page has redrawn."""
    return _redraw(page, lambda: _pick(page, name, value))


def _data(page, source: str, column: str) -> np.ndarray:
    """A column of a data source of the page, as the browser holds it."""
    return np.array(page.evaluate(f"() => Array.from(({MODEL})('{source}').data.{column})"))


def _x2(page) -> np.ndarray:
    return _data(page, "time_source", "x2")


def _type_bad(page, name: str, text: str, expected: str) -> None:
    """Type ``text`` into the field ``name``; wait for the page's message to say ``expected``."""
    field = _field(page, name)
    field.fill(text)
    field.press("Enter")
    _await_message(page, expected)


def _await_message(page, expected: str) -> None:
    page.wait_for_function(f"() => ({MODEL})('message').text.includes({expected!r})", timeout=10_000)


def _library(law: FrictionLaw, pressure: float):
    """The modes, the critical pressure at SPEED and the 0.2 s run from rest at
    ``pressure``, computed with the stability and simulation API (not the explorer)."""
    problem = BrakeProblem(friction=law)
    at = {"pressure": pressure, "speed": SPEED}
    onset = critical_value(problem, "pressure", 1000, 100_000, fixed={"speed": SPEED})
    run = simulate(parameters_of(problem.vector(at)), duration=0.2, dt=1e-5, sample_rate=20_000.0, friction=law)
    return problem.modes(at), onset, run["x2"].values * 1e6


def _check_friction_law(page, server, pressure: float, latencies: list[float]) -> None:
    """Switch the law, its parameter and its treatment; each choice reaches the verdict,
    the mode table, the critical pressure, the map and the time response."""
    x2_cubic, boundary_cubic = _x2(page), _data(page, "boundary_source", "pressure")

    # coulomb: no slope, stable at every pressure; the run is the library's to the digit
    latencies.append(_select(page, "friction_law", "coulomb"))
    modes, onset, x2 = _library(FrictionLaw.of("coulomb"), pressure)
    assert modes.stable and onset.stable_throughout
    assert "UNSTABLE" not in _text(page, "verdict") and f"{modes.max_real:.3g} 1/s" in _text(page, "verdict")
    assert "stable for every pressure" in _text(page, "onset") and "UNSTABLE" not in _text(page, "modes")
    assert "coulomb law" in _text(page, "status") and "map" in _text(page, "status")
    np.testing.assert_allclose(_x2(page), x2, rtol=1e-9, atol=1e-9)
    assert not np.allclose(x2, x2_cubic)
    assert np.isnan(_data(page, "boundary_source", "pressure")).all()  # no boundary on the new map

    # decaying with delta = 0.5 s/m: unstable far below the cubic law's 11 kN
    latencies.append(_select(page, "friction_law", "decaying"))
    latencies.append(_set_field(page, "delta", "0.5"))
    law = FrictionLaw.of("decaying", delta=0.5)
    modes, onset, x2 = _library(law, pressure)
    assert not modes.stable and onset.critical_value < 2000
    assert _text(page, "verdict").startswith(f"steady sliding is UNSTABLE ({len(modes.unstable_modes)} modes")
    assert _text(page, "modes").count("UNSTABLE") == len(modes.unstable_modes)
    assert f"above p = {onset.critical_value:.0f} N" in _text(page, "onset")
    np.testing.assert_allclose(_x2(page), x2, rtol=1e-9, atol=1e-9)
    boundary = _data(page, "boundary_source", "pressure")
    assert np.nanmin(boundary) < 2000 < np.nanmin(boundary_cubic)
    x2_sgn = _x2(page)

    # bad friction parameters: a message, the server lives on, the plots stay
    _type_bad(page, "delta", "-0.5", "delta = -0.5")
    assert server.poll() is None and np.array_equal(_x2(page), x2_sgn)
    latencies.append(_set_field(page, "delta", "0.5"))
    # tanh at eps = 1 mm/s: too stiff at sticking for RK4 within one update: refused
    _pick(page, "friction_model", "tanh")
    _await_message(page, "raise eps")
    _type_bad(page, "eps", "0", "eps = 0.0: must be a positive")
    _type_bad(page, "eps", "-1 mm/s", "eps = -0.001")
    assert server.poll() is None and np.array_equal(_x2(page), x2_sgn)
    latencies.append(_set_field(page, "eps", "0.05"))
    assert _text(page, "message") == "" and "tanh (eps = 0.05 m/s)" in _text(page, "status")
    assert not np.allclose(_x2(page), x2_sgn)  # the stick phases are regularised

    # back to the paper's law, event-driven: the library's event-driven run
    latencies.append(_select(page, "friction_law", "cubic"))
    latencies.append(_select(page, "friction_model", "event"))
    law = FrictionLaw.of("cubic", "event")
    modes, onset, x2 = _library(law, pressure)
    assert "UNSTABLE (1 mode growing)" in _text(page, "verdict") and "event-driven" in _text(page, "status")
    assert f"above p = {onset.critical_value:.0f} N" in _text(page, "onset")
    np.testing.assert_allclose(_x2(page), x2, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(_data(page, "boundary_source", "pressure"), boundary_cubic, equal_nan=True)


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
            spectrum_below, phase_below = _data(page, "spectrum_source", "x2"), _data(page, "phase_source", "q")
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
            # the spectrum and the phase plane were redrawn from the new run
            assert not np.array_equal(_data(page, "spectrum_source", "x2"), spectrum_below)
            assert not np.array_equal(_data(page, "phase_source", "q"), phase_below)

            # another disc: the map is recomputed for it within the same update
            map_before = page.locator(".explorer-stability-map").screenshot()
            boundary = _data(page, "boundary_source", "pressure")
            latencies.append(_set_field(page, "disc_stiffness", "4e7"))
            assert "map" in _text(page, "status")
            assert not np.allclose(_data(page, "boundary_source", "pressure"), boundary, equal_nan=True)
            assert page.locator(".explorer-stability-map").screenshot() != map_before
            latencies.append(_set_field(page, "disc_stiffness", f"{defaults()['disc_stiffness']:g}"))

            # bad input: a message in the page, the server lives on, the plots stay
            _type_bad(page, "pressure", "a lot", "cannot read")
            assert server.poll() is None
            assert np.array_equal(_x2(page), x2_above)
            latencies.append(_set_field(page, "pressure", f"{above:.0f}"))  # valid again: the message goes
            assert _text(page, "message") == ""
            _type_bad(page, "mu_m", "0.6", "mu_m")  # a number, but a friction law the model rejects
            assert server.poll() is None and "UNSTABLE" in _text(page, "verdict")
            ARTIFACTS.mkdir(exist_ok=True)
            page.screenshot(path=str(ARTIFACTS / "explorer-bad-input.png"), clip={"x": 0, "y": 0, "width": 340,
                                                                                  "height": 1180})  # fmt: skip
            latencies.append(_set_field(page, "mu_m", f"{defaults()['mu_m']:g}"))
            assert _text(page, "message") == "" and "UNSTABLE" in _text(page, "verdict")

            page.wait_for_timeout(300)  # let the canvases finish drawing
            ARTIFACTS.mkdir(exist_ok=True)
            page.screenshot(path=str(ARTIFACTS / "explorer.png"), full_page=True)

            _check_friction_law(page, server, float(f"{above:.0f}"), latencies)
            assert server.poll() is None
        finally:
            browser.close()
    print(f"update latency in the browser: {', '.join(f'{t * 1e3:.0f} ms' for t in latencies)}")
    (ARTIFACTS / "explorer-latency.json").write_text(json.dumps({"seconds": latencies}))
    # the latency (the "within a second") is measured and kept as an artifact, not
    # asserted: speed is a measurement (each update above waited at most 10 s to arrive)
    assert server.poll() is None
