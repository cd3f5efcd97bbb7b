"""The explorer's page: parameters in (sliders and fields), one short run and the modes of
steady sliding out, redrawn on every change.

Each control is a text field (units allowed: ``"12 kN"``, ``"11 m/s"``) with a slider
beside it; moving the slider writes the field, and the field drives the update. An
update (:func:`evaluate`) is a simulation of ``duration`` s from rest (fixed-step RK4),
the amplitude spectrum of the fixed pad and the disc, the phase plane of one
coordinate, the complex eigenvalue analysis of steady sliding at the same parameters
(:mod:`brakevib.stability`) and the critical pressure at the current speed. The
pressure-speed stability map is recomputed whenever a parameter other than pressure,
speed and duration changes (a few tenths of a second; the last few maps are cached), and
the current operating point is marked on it.

The friction law (:class:`~brakevib.model.friction.FrictionLaw`: ``cubic``, ``decaying``,
``coulomb``) and its treatment of the jump at vr = 0 (``sgn``, ``tanh`` with ``eps``,
``event``-driven stick-slip) are two selectors (:data:`CHOICES`); the run, the modes, the
critical pressure and the map all use the chosen law.

Bad input never stops the server: it shows as a message in the page and the plots keep
the last valid state.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from ..analysis import spectrum
from ..errors import BrakevibError, ParameterError
from ..model.brake import BRAKE, STATE_NAMES, pack
from ..model.friction import LAWS, TREATMENTS, FrictionLaw
from ..model.parameters import BrakeParameters
from ..model.quantity import Quantity
from ..simulation import representative_states, simulate
from ..stability import BrakeProblem, ModalAnalysis, Onset, critical_value, stability_map

SPECTRUM_BAND = (0.0, 1000.0)
"""Frequency band of the explorer's spectrum [Hz]: the disc modes (276 Hz tangential,
560 Hz normal at Table 1) and their first harmonics."""

MAP_PRESSURES = np.linspace(1000.0, 40000.0, 40)
"""Pressure axis of the stability map [N]."""

MAP_SPEEDS = np.linspace(0.0, 100.0, 26)
"""Speed axis of the stability map [km/h]."""

CRITICAL_RANGE = (100.0, 100_000.0)
"""Search range of the critical pressure at the current speed [N]."""

MAX_STEP = 1e-5
"""Largest RK4 step [s]; smaller when a stiff setting needs it: |lambda| dt <= 0.2 for the
modes of steady sliding, and |lambda| dt <= :data:`STIFF_STEP` at sticking (vr = 0), where
the tanh treatment is stiffest."""

STIFF_STEP = 2.0
"""|lambda| dt at sticking: inside RK4's stability region (2.78 on the real axis), not
resolving the overdamped relaxation of a regularised law."""

SAMPLE_RATE = 20_000.0
"""Output sampling of the explorer's runs [Hz]."""

MAX_STEPS = 4_000_000
"""Most RK4 steps one update may take (about a second): a stiffer setting or a longer run
is refused with a message rather than leaving the page unanswered."""


@dataclass(frozen=True)
class Control:
    """One input of the page: a text field and a slider in the user unit of its
    :class:`~brakevib.model.quantity.Quantity` (the brake's own, ``BRAKE.quantity``,
    where the page sets one of its quantities: the speed in km/h, ``pad_stiffness`` =
    k1 = k3, ...). A control that is not a ``parameter`` is a parameter of the friction
    law (``eps``, ``delta``: :func:`friction_from`) or a run setting (the duration).
    ``caption`` overrides the quantity's long name on the page.
    """

    quantity: Quantity
    default: float
    start: float
    end: float
    step: float
    parameter: bool = True
    caption: str = ""

    @property
    def name(self) -> str:
        return self.quantity.name

    @property
    def label(self) -> str:
        return self.caption or self.quantity.long_name or self.name

    @property
    def unit(self) -> str:
        """The unit of the field and the slider."""
        return self.quantity.display_unit

    @property
    def symbols(self) -> tuple[str, ...]:
        """The :class:`BrakeParameters` fields it sets (all to the same value)."""
        return self.quantity.fields if self.parameter else ()

    @property
    def scale(self) -> float:
        """SI value of one unit of the control (km/h -> m/s: 1 / 3.6)."""
        return self.quantity.factor

    @property
    def title(self) -> str:
        return f"{self.label} [{self.unit}]" if self.unit else self.label

    def parse(self, text: str) -> float:
        """The value of ``text`` in the control's unit; :class:`ParameterError` if bad."""
        return self.quantity.parse(text, what=self.label) / self.scale

    def format(self, value: float) -> str:
        return f"{value:.6g}"


@dataclass(frozen=True)
class Choice:
    """One selector of the page: ``options`` as (value, label) pairs."""

    name: str
    label: str
    options: tuple[tuple[str, str], ...]
    default: str


_T1 = BrakeParameters()
_LAW = FrictionLaw()
_LAW_LABELS = {"cubic": "cubic (the paper's Stribeck law, Eq. 8)", "decaying": "decaying (mu_s / (1 + delta |vr|))",
               "coulomb": "coulomb (constant mu_m)"}  # fmt: skip
_TREATMENT_LABELS = {"auto": "auto (RK4, located stick-slip switches)", "sgn": "sgn (the paper's)",
                     "tanh": "tanh (regularised by eps)", "event": "event-driven stick-slip"}  # fmt: skip

CHOICES: tuple[Choice, ...] = (
    Choice("friction_law", "friction law", tuple((n, _LAW_LABELS[n]) for n in LAWS), _LAW.law),
    Choice("friction_model", "treatment of the jump at vr = 0", tuple((n, _TREATMENT_LABELS[n]) for n in TREATMENTS),
           _LAW.treatment),
)  # fmt: skip
"""The page's selectors: the friction law and its treatment (the CLI's ``--friction-law``
and ``--friction-model``)."""


def _brake(name: str, default: float, start: float, end: float, step: float, label: str = "", **unit) -> Control:
    """A control of the brake's quantity ``name`` (``BRAKE.quantity``), in ``user_unit``
    when given."""
    quantity = BRAKE.quantity(name)
    return Control(dataclasses.replace(quantity, **unit) if unit else quantity, default, start, end, step, caption=label)


CONTROLS: tuple[Control, ...] = (
    _brake("pressure", _T1.pressure, 0.0, 40000.0, 100.0),
    _brake("speed", round(_T1.speed * 3.6, 6), 0.0, 100.0, 1.0),
    _brake("pad_stiffness", _T1.k1, 5e6, 1e8, 1e6),
    _brake("disc_stiffness", _T1.k2x, 5e6, 1e8, 1e6),
    Control(Quantity("support_damping", "N*s/m", "support damping c1 = c3 = c2x = c2y",
                     targets=("c1", "c3", "c2x", "c2y"), bounds=(0.0, math.inf)), _T1.c1, 0.0, 2000.0, 5.0),
    Control(Quantity("contact_damping", "N*s/m", "contact damping c12 = c23", targets=("c12", "c23"),
                     bounds=(0.0, math.inf)), _T1.c12, 0.0, 2000.0, 5.0),
    _brake("mu_s", _T1.mu_s, 0.05, 1.0, 0.01, "static friction mu_s"),
    _brake("mu_m", _T1.mu_m, 0.0, 1.0, 0.01, "minimum friction mu_m"),
    _brake("v_m", round(_T1.v_m * 3.6, 6), 5.0, 200.0, 1.0, "speed of the friction minimum v_m", user_unit="km/h"),
    Control(Quantity("eps", "m/s", "tanh regularisation velocity eps"), _LAW.eps, 1e-4, 0.1, 1e-4, parameter=False),
    Control(Quantity("delta", "s/m", "decay rate delta of the decaying law"), _LAW.delta, 0.0, 5.0, 0.05,
            parameter=False),
    Control(Quantity("duration", "s", "simulated time"), 0.2, 0.05, 1.0, 0.01, parameter=False),
)  # fmt: skip
"""The page's inputs, in order; defaults are Table 1 at p = 4000 N, v = 40 km/h."""

CONTROL = {c.name: c for c in CONTROLS}
MAP_FIXED = tuple(c.name for c in CONTROLS if c.name not in ("pressure", "speed", "duration"))
"""Controls the stability map depends on (it varies pressure and speed itself)."""


def default_values() -> dict[str, float | str]:
    """Every input at its default: the controls (user units) and the selectors."""
    return {c.name: c.default for c in CONTROLS} | {c.name: c.default for c in CHOICES}


def parse_inputs(texts: dict[str, str]) -> tuple[dict[str, float | str], list[str]]:
    """Read every field and selector: (values in user units, one message per bad input)."""
    values, errors = {}, []
    for control in CONTROLS:
        text = texts.get(control.name, control.format(control.default))
        try:
            values[control.name] = control.parse(text)
        except BrakevibError as exc:
            errors.append(str(exc))
    for choice in CHOICES:
        values[choice.name] = texts.get(choice.name, choice.default)
    if not errors and not 0 < values["duration"] <= 2.0:
        errors.append(f"simulated time = {values['duration']:g} s: must be above 0 and at most 2 s")
    if not errors:
        try:
            friction_from(values)
        except BrakevibError as exc:
            errors.append(str(exc))
    return values, errors


def friction_from(values: dict[str, float | str]) -> FrictionLaw:
    """The validated friction law of ``values`` (law, treatment, eps, delta); a bad one
    (eps <= 0, delta < 0, an unknown name) raises :class:`ParameterError`. The page keeps
    delta's field when another law is chosen; that law does not take it."""
    value = default_values() | values
    eps, delta = (float(value[name]) * CONTROL[name].scale for name in ("eps", "delta"))
    law = FrictionLaw.of(str(value["friction_law"]), str(value["friction_model"]), eps, delta)
    return law if law.law == "decaying" else FrictionLaw.of(law.law, law.treatment, eps)


def friction_label(law: FrictionLaw) -> str:
    """The law in a few words: ``decaying law (delta = 0.5 s/m), tanh (eps = 0.001 m/s)``."""
    text = f"{law.law} law" + (f" (delta = {law.delta:g} s/m)" if law.law == "decaying" else "")
    return text + ", " + (f"tanh (eps = {law.eps:g} m/s)" if law.treatment == "tanh" else law.treatment)


def parameters_from(values: dict[str, float]) -> BrakeParameters:
    """Validated brake parameters: Table 1 with the controls' values (SI) applied."""
    changes = {}
    for control in CONTROLS:
        for symbol in control.symbols:
            changes[symbol] = values.get(control.name, control.default) * control.scale
    return BrakeParameters.preset("table1").with_(**changes)


@dataclass
class Evaluation:
    """Everything one update shows, and how long each part took [s]."""

    values: dict[str, float | str]
    params: BrakeParameters
    friction: FrictionLaw
    run: xr.Dataset
    spectrum: xr.Dataset
    modes: ModalAnalysis
    onset: Onset
    dt: float | None
    """The RK4 step [s]; None for the event-driven treatment (adaptive steps)."""
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def integration(self) -> str:
        """How the run was integrated, for the status line."""
        if self.dt is None:
            return f"event-driven, {self.run.attrs['transitions']} stick-slip transitions"
        if "transitions" in self.run.attrs:  # auto: switching on the fixed step
            return f"dt = {self.dt:.3g} s, {self.run.attrs['transitions']} stick-slip transitions located in the steps"
        return f"dt = {self.dt:.3g} s"

    @property
    def verdict(self) -> str:
        """One line: stable or unstable, the largest real part and its frequency."""
        worst = self.modes.least_stable
        count = len(self.modes.unstable_modes)
        word = "STABLE" if self.modes.stable else f"UNSTABLE ({count} mode{'' if count == 1 else 's'} growing)"
        return (f"steady sliding is {word}: largest real part {self.modes.max_real:.3g} 1/s "
                f"at {worst.frequency_hz:.1f} Hz")  # fmt: skip

    @property
    def onset_text(self) -> str:
        speed = self.values["speed"]
        if self.onset.critical_value is None:
            lo, hi = self.onset.range
            where = "stable" if self.onset.stable_throughout else "unstable"
            return f"at {speed:g} km/h steady sliding is {where} for every pressure from {lo:g} to {hi:g} N"
        side = "above" if self.onset.unstable_side == "above" else "below"
        return (f"at {speed:g} km/h it loses stability {side} p = {self.onset.critical_value:.0f} N "
                f"(mode at {self.onset.frequency_hz:.1f} Hz)")  # fmt: skip


def choose_step(params: BrakeParameters, friction: FrictionLaw, modes: ModalAnalysis, duration: float) -> float:
    """The step [s] the explorer's run takes with RK4 (:func:`brakevib.integrate.rk4.rk4_step`,
    through :func:`~brakevib.simulation.simulate`): :data:`MAX_STEP` or less where the
    modes need it (:data:`STIFF_STEP`), a whole number of steps per output sample; :class:`ParameterError` if ``duration`` would take more
    than :data:`MAX_STEPS` of them."""
    fastest = float(np.max(np.abs(modes.eigenvalues)))
    p = pack(params, friction)
    stiffest = max(float(np.max(np.abs(np.linalg.eigvals(BRAKE.jac(0.0, z, p)))))
                   for z in representative_states(params, friction))  # fmt: skip
    dt = min([MAX_STEP] + [factor / rate for factor, rate in ((0.2, fastest), (STIFF_STEP, stiffest)) if rate > 0])
    dt = 1.0 / (SAMPLE_RATE * math.ceil(1.0 / (SAMPLE_RATE * dt)))
    steps = duration / dt
    if steps > MAX_STEPS:
        stiff = STIFF_STEP * fastest < 0.2 * stiffest  # the step at sticking is the smaller
        remedy = "raise eps" if stiff and friction.treatment == "tanh" else "soften the stiffness"
        what = f"{'sticking' if stiff else 'steady sliding'}: |lambda| up to {max(fastest, stiffest):.3g} 1/s"
        raise ParameterError(
            f"these parameters need RK4 steps of {dt:.2g} s ({what}): {steps:.2g} steps for {duration:g} s, "
            f"more than the explorer's {MAX_STEPS:.0e} per update; shorten the simulated time or {remedy}"
        )
    return dt


def evaluate(values: dict[str, float | str]) -> Evaluation:
    """One update of the page at ``values`` (user units and selector names, as
    :func:`parse_inputs` returns; missing ones at their defaults).

    Raises :class:`BrakevibError` for parameters the model rejects or a run that diverges.
    """
    clock = time.perf_counter()
    timings = {}
    values = default_values() | values
    params = parameters_from(values)
    friction = friction_from(values)
    problem = BrakeProblem(params, friction)
    modes = problem.modes()
    onset = critical_value(problem, "pressure", *CRITICAL_RANGE, fixed={"speed": values["speed"]}, samples=24)
    timings["stability"] = time.perf_counter() - clock

    start = time.perf_counter()
    dt = choose_step(params, friction, modes, values["duration"])
    if friction.event_driven:  # adaptive steps; the RK4 step above only bounds the work
        dt = None
    run = simulate(params, duration=values["duration"], dt=dt or MAX_STEP, sample_rate=SAMPLE_RATE, friction=friction)
    spec = spectrum(run, ["x1", "x2"], band=SPECTRUM_BAND)
    timings["simulation"] = time.perf_counter() - start
    timings["total"] = time.perf_counter() - clock
    return Evaluation(values, params, friction, run, spec, modes, onset, dt, timings)


@functools.lru_cache(maxsize=4)
def pressure_speed_map(fixed: tuple[tuple[str, float | str], ...]) -> xr.Dataset:
    """The stability map over :data:`MAP_PRESSURES` x :data:`MAP_SPEEDS` with the other
    inputs at ``fixed`` (user units, as :func:`map_key` gives), its boundary traced along
    pressure."""
    values = default_values() | dict(fixed)
    problem = BrakeProblem(parameters_from(values), friction_from(values))
    return stability_map(problem, ("pressure", MAP_PRESSURES), ("speed", MAP_SPEEDS), rtol=1e-6)


def map_key(values: dict[str, float | str]) -> tuple[tuple[str, float | str], ...]:
    """The inputs the map depends on: steady sliding does not see eps unless the treatment
    is tanh, nor delta unless the law decays, and the auto and event treatments' is that of sgn."""
    friction = friction_from(values)
    unused = {"eps": friction.treatment != "tanh", "delta": friction.law != "decaying"}
    key = tuple((name, float(values[name])) for name in MAP_FIXED if not unused.get(name, False))
    return key + (("friction_law", friction.law), ("friction_model", "tanh" if friction.treatment == "tanh" else "sgn"))


# -- the Bokeh document ----------------------------------------------------------------


def _mode_rows(modes: ModalAnalysis) -> dict[str, list]:
    rows = {"frequency": [], "growth_rate": [], "damping_ratio": [], "state": [], "participation": []}
    for mode in modes.modes:
        rows["frequency"].append(mode.frequency_hz)
        rows["growth_rate"].append(mode.growth_rate)
        rows["damping_ratio"].append(mode.damping_ratio)
        rows["state"].append("UNSTABLE" if mode.unstable else "stable")
        rows["participation"].append(", ".join(f"{c} {s:.2f}" for c, s in mode.dominant(3) if s >= 0.01))
    return rows


def _mode_table(rows: dict[str, list]) -> str:
    head = ("frequency [Hz]", "growth rate [1/s]", "damping ratio", "stability", "main participation")
    cell = "padding:2px 14px 2px 4px;text-align:{}"
    html = ["<table style='border-collapse:collapse;font-size:13px'><tr>"]
    html += [f"<th style='{cell.format('left')};border-bottom:1px solid #999'>{h}</th>" for h in head]
    html.append("</tr>")
    for f, g, z, st, share in zip(*(rows[k] for k in ("frequency", "growth_rate", "damping_ratio", "state",
                                                      "participation"))):  # fmt: skip
        color = "#b00020;font-weight:bold" if st == "UNSTABLE" else "inherit"
        html.append(f"<tr style='color:{color}'><td style='{cell.format('right')}'>{f:.2f}</td>"
                    f"<td style='{cell.format('right')}'>{g:.4g}</td><td style='{cell.format('right')}'>{z:.4g}</td>"
                    f"<td style='{cell.format('left')}'>{st}</td><td style='{cell.format('left')}'>{share}</td></tr>")
    html.append("</table>")
    return "".join(html)


def _map_image(ds: xr.Dataset) -> dict[str, list]:
    p, v = ds["pressure"].values, ds["speed"].values
    dp, dv = p[1] - p[0], v[1] - v[0]
    return {"image": [ds["max_real"].values], "x": [p[0] - dp / 2], "y": [v[0] - dv / 2],
            "dw": [p[-1] - p[0] + dp], "dh": [v[-1] - v[0] + dv]}  # fmt: skip


def _boundary(ds: xr.Dataset) -> dict[str, list]:
    b = ds["boundary"].values[:, 0] if "boundary" in ds else np.full(ds.sizes["speed"], np.nan)
    return {"pressure": list(b), "speed": list(ds["speed"].values)}


def make_document(doc, initial_map: xr.Dataset | None = None) -> None:
    """Build the explorer page into the Bokeh document ``doc``."""
    from bokeh.layouts import column, row
    from bokeh.models import ColorBar, ColumnDataSource, Div, LinearColorMapper, Select, Slider, TextInput
    from bokeh.palettes import RdBu10
    from bokeh.plotting import figure

    defaults = default_values()
    fields = {c.name: TextInput(title=c.title, value=c.format(c.default), name=c.name, width=300) for c in CONTROLS}
    selects = {c.name: Select(title=c.label, value=c.default, options=list(c.options), name=c.name, width=300,
                              css_classes=[f"explorer-{c.name.replace('_', '-')}"])
               for c in CHOICES}  # fmt: skip
    sliders = {c.name: Slider(start=c.start, end=c.end, step=c.step, value=min(max(c.default, c.start), c.end),
                              show_value=False, title=None, name=f"{c.name}_slider", width=300)
               for c in CONTROLS}  # fmt: skip

    header = Div(text="<h2 style='margin:0'>brakevib explorer</h2><p style='margin:2px 0'>disc brake model, "
                 "Table 1 parameters; fields take units (<code>12 kN</code>, <code>11 m/s</code>)</p>", width=320)

    def div(name: str, width: int, **styles) -> Div:
        # the css class lets a browser test find the element; the name, the Bokeh model
        return Div(text="", name=name, css_classes=[f"explorer-{name.replace('_', '-')}"], width=width,
                   styles=styles)  # fmt: skip

    message = div("message", 320, color="#b00020", **{"font-weight": "bold"})
    status = div("status", 320, color="#555")
    verdict = div("verdict", 640, **{"font-size": "1.25em", "font-weight": "bold"})
    onset = div("onset", 640)

    time_source = ColumnDataSource({"t": [], "x1": [], "x2": []}, name="time_source")
    spec_source = ColumnDataSource({"f": [], "x1": [], "x2": []}, name="spectrum_source")
    phase_source = ColumnDataSource({"q": [], "dq": []}, name="phase_source")
    mode_source = ColumnDataSource(_mode_rows(ModalAnalysis((), np.zeros(0), np.zeros(0), ())), name="mode_source")
    map_source = ColumnDataSource({"image": [], "x": [], "y": [], "dw": [], "dh": []}, name="map_source")
    boundary_source = ColumnDataSource({"pressure": [], "speed": []}, name="boundary_source")
    point_source = ColumnDataSource({"pressure": [], "speed": [], "color": []}, name="point_source")

    def plot(name: str, title: str, **kw):
        return figure(title=title, name=name, css_classes=[f"explorer-{name.replace('_', '-')}"], width=520, **kw)

    time_plot = plot("time_response", "time response from rest", height=280, x_axis_label="time [ms]",
                     y_axis_label="tangential displacement [µm]")  # fmt: skip
    time_plot.line("t", "x1", source=time_source, color="#d95f02", legend_label="x1 fixed pad")
    time_plot.line("t", "x2", source=time_source, color="#1b9e77", legend_label="x2 disc")

    spec_plot = plot("spectrum", "amplitude spectrum", height=280, x_axis_label="frequency [Hz]",
                     y_axis_label="amplitude [µm]", x_range=SPECTRUM_BAND)  # fmt: skip
    spec_plot.line("f", "x1", source=spec_source, color="#d95f02", legend_label="x1 fixed pad")
    spec_plot.line("f", "x2", source=spec_source, color="#1b9e77", legend_label="x2 disc")
    for fig in (time_plot, spec_plot):  # legends above the plot: inside they hide the traces
        fig.legend.orientation = "horizontal"
        fig.add_layout(fig.legend[0], "above")

    coordinate = Select(title="phase plane of", value="x2", options=list(STATE_NAMES[:6]), name="coordinate",
                        width=120)  # fmt: skip
    phase_plot = plot("phase_plane", "phase plane", height=300, x_axis_label="x2 [µm]",
                      y_axis_label="dx2/dt [mm/s]")  # fmt: skip
    phase_plot.line("q", "dq", source=phase_source, color="#7570b3")

    mapper = LinearColorMapper(palette=RdBu10, low=-1.0, high=1.0)
    map_plot = plot("stability_map", "pressure-speed stability map (red: unstable)", height=300,
                    x_axis_label="brake force p [N]", y_axis_label="braking speed v [km/h]",
                    x_range=(MAP_PRESSURES[0], MAP_PRESSURES[-1]), y_range=(MAP_SPEEDS[0], MAP_SPEEDS[-1]))  # fmt: skip
    map_plot.image(image="image", x="x", y="y", dw="dw", dh="dh", source=map_source, color_mapper=mapper)
    map_plot.line("pressure", "speed", source=boundary_source, color="black", line_width=2)
    map_plot.scatter("pressure", "speed", source=point_source, marker="star", size=22, fill_color="color",
                     line_color="white", line_width=1.5)  # fmt: skip
    map_plot.add_layout(ColorBar(color_mapper=mapper, title="max Re λ [1/s], saturated", width=10), "right")
    map_note = div("map_note", 520, color="#555")
    map_note.text = ("star: the current point; black line: the critical pressure, traced by root finding; "
                     "the map is for the current parameters and friction law")  # fmt: skip

    # an HTML table: Bokeh 3.9's DataTable does not redraw when its source changes
    table = div("modes", 900)

    state = {"evaluation": None, "map_key": None, "updates": 0}

    def show_map(ds: xr.Dataset, key) -> None:
        # growth rates of the pad modes at high pressure dwarf those near the boundary:
        # saturate the colours at the median magnitude so that both sides read
        growth = ds["max_real"].values
        bound = float(np.nanmedian(np.abs(growth))) or 1.0
        mapper.low, mapper.high = -bound, bound
        map_source.data = _map_image(ds)
        boundary_source.data = _boundary(ds)
        state["map_key"] = key
        law = dict(key)
        map_plot.title.text = f"pressure-speed stability map, {law['friction_law']} law (red: unstable)"

    def show_phase() -> None:
        evaluation = state["evaluation"]
        if evaluation is None:
            return
        name = coordinate.value
        phase_source.data = {"q": evaluation.run[name].values * 1e6, "dq": evaluation.run["d" + name].values * 1e3}
        phase_plot.xaxis.axis_label = f"{name} [µm]"
        phase_plot.yaxis.axis_label = f"d{name}/dt [mm/s]"

    def update() -> None:
        clock = time.perf_counter()
        values, errors = parse_inputs({name: f.value for name, f in (fields | selects).items()})
        if errors:
            message.text = "; ".join(errors) + " (the plots show the last valid input)"
            return
        key = map_key(values)
        try:
            evaluation = evaluate(values)
            if key != state["map_key"]:
                start = time.perf_counter()
                show_map(pressure_speed_map(key), key)
                evaluation.timings["map"] = time.perf_counter() - start
        except BrakevibError as exc:
            message.text = f"{exc} (the plots show the last valid input)"
            return
        except Exception as exc:  # never let a callback take the page down
            message.text = f"internal error: {type(exc).__name__}: {exc}"
            return
        message.text = ""
        state["evaluation"] = evaluation
        run = evaluation.run
        time_source.data = {"t": run["time"].values * 1e3, "x1": run["x1"].values * 1e6,
                            "x2": run["x2"].values * 1e6}  # fmt: skip
        spec = evaluation.spectrum
        spec_source.data = {"f": spec["frequency"].values, "x1": spec["x1"].values * 1e6,
                            "x2": spec["x2"].values * 1e6}  # fmt: skip
        show_phase()
        rows = _mode_rows(evaluation.modes)
        mode_source.data = rows
        table.text = _mode_table(rows)
        unstable = not evaluation.modes.stable
        verdict.text = evaluation.verdict
        verdict.styles = {**verdict.styles, "color": "#b00020" if unstable else "#1b7837"}
        onset.text = evaluation.onset_text
        point_source.data = {"pressure": [values["pressure"]], "speed": [values["speed"]],
                             "color": ["#b00020" if unstable else "#1b7837"]}  # fmt: skip
        state["updates"] += 1
        took = time.perf_counter() - clock
        timings = {k: f"{v * 1e3:.0f} ms" for k, v in evaluation.timings.items()}
        map_time = f", map {timings['map']}" if "map" in timings else ""
        status.text = (f"update {state['updates']}: {took * 1e3:.0f} ms (simulation {timings['simulation']}, "
                       f"stability {timings['stability']}{map_time}; {friction_label(evaluation.friction)}, "
                       f"{evaluation.integration})")  # fmt: skip

    def on_field(name):
        def callback(attr, old, new):
            control = CONTROL[name]
            try:
                value = control.parse(new)
            except BrakevibError:
                pass
            else:
                slider = sliders[name]
                slider.value = min(max(value, slider.start), slider.end)
            update()

        return callback

    def on_slider(name):
        def callback(attr, old, new):
            fields[name].value = CONTROL[name].format(new)  # the field's callback updates

        return callback

    for name in fields:
        fields[name].on_change("value", on_field(name))
        sliders[name].on_change("value_throttled", on_slider(name))
    for select in selects.values():
        select.on_change("value", lambda attr, old, new: update())
    coordinate.on_change("value", lambda attr, old, new: show_phase())

    key = map_key(defaults)
    show_map(initial_map if initial_map is not None else pressure_speed_map(key), key)
    update()

    inputs = [header, message]
    for c in CONTROLS:
        if c.name == "eps":  # the law's selectors, then its parameters
            inputs += list(selects.values())
        inputs += [fields[c.name], sliders[c.name]]
    inputs.append(status)
    page = row(
        column(*inputs, width=330),
        column(verdict, onset, table, row(time_plot, spec_plot), row(column(coordinate, phase_plot),
               column(map_plot, map_note))),  # fmt: skip
    )
    doc.add_root(page)
    doc.title = "brakevib explorer"


def serve(host: str = "127.0.0.1", port: int = 5006, open_browser: bool = True) -> None:
    """Serve the explorer at ``http://host:port/`` until interrupted.

    The first run compiles the model (numba, cached on disk) and the stability map is
    computed once, both before the server listens, so that the page answers at once.
    """
    from bokeh.server.server import Server

    clock = time.perf_counter()
    defaults = default_values()
    evaluate(defaults)  # compile / load the compiled kernels
    evaluate(defaults | {"friction_model": "event", "duration": 0.01})  # and the event-driven integrator
    initial_map = pressure_speed_map(map_key(defaults))
    if host in ("127.0.0.1", "localhost", "::1"):
        origins = {f"127.0.0.1:{port}", f"localhost:{port}", f"{host}:{port}"}
    else:  # served beyond this machine on purpose: browsers reach it under names unknown here
        origins = {"*"}
    try:
        server = Server({"/": functools.partial(make_document, initial_map=initial_map)}, address=host, port=port,
                        allow_websocket_origin=sorted(origins), num_procs=1)  # fmt: skip
    except OSError as exc:
        raise BrakevibError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None
    server.start()
    url = f"http://{host}:{port}/"
    print(f"brakevib explorer at {url} (ready in {time.perf_counter() - clock:.1f} s; Ctrl+C stops it)", flush=True)
    if open_browser:
        server.io_loop.add_callback(server.show, "/")
    try:
        server.io_loop.start()
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
