"""What several commands parse alike: the brake's parameters from presets, options,
``--set SYMBOL=VALUE`` and a TOML config file, the friction law and treatment
(:func:`friction_options`, one set of options for every command) and the sliding speed,
with units at this boundary only."""

from __future__ import annotations

import functools
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import click

from ..errors import ConfigError, ParameterError
from ..model import DEFAULT_SYSTEM, SYSTEM_HELP
from ..model.friction import DEFAULT_TREATMENT, LAWS, TREATMENTS, FrictionLaw
from ..model.parameters import BrakeParameters
from ..units import to_si

CONFIG_KEYS = {
    "preset": str, "pressure": (int, float, str), "speed": (int, float, str), "duration": (int, float, str),
    "dt": (int, float, str), "sample_rate": (int, float, str), "eps": (int, float, str),
    "formulation": str, "initial": str, "method": str, "parameters": dict, "perturb": dict,
    "friction_law": str, "friction_model": str, "delta": (int, float, str), "deceleration": (int, float, str),
    "rtol": (int, float, str), "system": str, "speed_profile": str,
}  # fmt: skip
"""Keys a config file may hold, and their TOML types."""

PRESSURE_HELP = "brake force p on each pad; N unless a unit is given ('4 kN')"
SPEED_HELP = ("sliding speed: the brake's braking speed v, km/h unless a unit is given ('11 m/s'); "
              "the belt's belt_speed, m/s")  # fmt: skip
FORMULATION_HELP = "the system's formulation (the brake: consistent, the default, or printed, Eq. 2 as printed)"
SET_HELP = "set a parameter by the paper's symbol, SI unless a unit is given: k2x=1e7, 'v_m=90 km/h' (repeatable)"

FRICTION_LAW_DEFAULT = "cubic"
FRICTION_MODEL_DEFAULT = DEFAULT_TREATMENT
"""The friction law and treatment of every command when none is given (one place)."""
FRICTION_LAW_HELP = (f"friction law mu(vr): {', '.join(LAWS)} (cubic: the paper's Eq. 8) "
                     f"[default: {FRICTION_LAW_DEFAULT}; brake and belt]")  # fmt: skip
FRICTION_MODEL_HELP = (f"treatment of the jump of mu at vr = 0: {', '.join(TREATMENTS)} (auto: fixed-step RK4 "
                       "whose contacts stick and slip, each switch located inside the step; sgn as printed, tanh "
                       "regularised by --eps, event: adaptive event-driven stick-slip, the reference) "
                       f"[default: {FRICTION_MODEL_DEFAULT}]")  # fmt: skip


MODEL_HELP = ("your own model as a file: FILE.toml, SI units, naming its mass, damping and stiffness matrices "
              "(.npy, .npz:KEY, .mtx or inline rows), the load vector and its friction contacts (docs/model-files.md); "
              "data, never code; the same as --system FILE.toml")  # fmt: skip


def _decorated(command, options: list):
    """``command`` with the click ``options`` in their order on its help."""
    for option in reversed(options):
        command = option(command)
    return command


def system_options(name: str = "system_name", default: str | None = DEFAULT_SYSTEM, help: str = SYSTEM_HELP):
    """Decorate a click command with the options that choose its system: ``--system``
    (argument ``name``, ``default``) and ``--model FILE.toml``, which means ``--system
    FILE.toml`` (the command's argument ``name`` receives it); both given is one error."""

    def decorate(command):
        @functools.wraps(command)
        def run(*args, model=None, **kwargs):
            if model is not None:
                source = click.get_current_context().get_parameter_source(name)
                if source not in (None, click.core.ParameterSource.DEFAULT):
                    raise ParameterError(f"--model {model} and --system {kwargs[name]}: give one (--model FILE.toml "
                                         "is --system FILE.toml)")  # fmt: skip
                if not model.strip().lower().endswith(".toml"):
                    raise ParameterError(f"--model {model}: a model file is FILE.toml (docs/model-files.md); a "
                                         "system in Python is --system FILE.py:NAME")  # fmt: skip
                kwargs[name] = model
            return command(*args, **kwargs)

        shown = {"show_default": True} if default is not None else {}
        run = click.option("--model", default=None, metavar="FILE.toml", help=MODEL_HELP)(run)
        return click.option("--system", name, default=default, help=help, **shown)(run)

    return decorate


def formulation_option(command):
    """Decorate a click command with ``--formulation`` (argument ``formulation``), in
    every command the same words."""
    return click.option("--formulation", default=None, help=FORMULATION_HELP)(command)


def friction_options(command):
    """Decorate a click command with the friction options every command shares:
    ``--friction-law --friction-model --eps --delta`` (arguments ``friction_law,
    friction_model, eps, delta``; resolve them with :func:`friction_choice`), and the
    removed ``--friction``, which only says how to write it now."""
    options = [
        click.option("--friction-law", default=None, help=FRICTION_LAW_HELP),
        click.option("--friction-model", default=None, help=FRICTION_MODEL_HELP),
        click.option("--eps", default=None, help="tanh regularisation velocity; m/s unless a unit is given [default: 1e-3]"),
        click.option("--delta", default=None, help="decay rate of the decaying law; s/m [default: 0]"),
        click.option("--friction", hidden=True, expose_value=False, callback=_removed_friction),
    ]  # fmt: skip
    return _decorated(command, options)


def _legacy_friction(value: object) -> FrictionLaw | None:
    """The law and treatment the removed ``--friction value`` meant (None for a name it
    never knew)."""
    try:
        return FrictionLaw.named(str(value))
    except ParameterError:
        return None


def _removed_friction(ctx, param, value):
    if value is None:
        return
    old = _legacy_friction(value)
    new = (f"--friction-law {old.law} --friction-model {old.treatment}" if old else
           f"--friction-law ({', '.join(LAWS)}) and --friction-model ({', '.join(TREATMENTS)})")  # fmt: skip
    raise ParameterError(f"--friction is gone: use {new}")


def brake_options(command):
    """Decorate a click command with the options that choose the brake's parameters:
    ``--pressure --speed --preset --set --config`` (arguments ``pressure, speed, preset,
    sets, config``)."""
    return _decorated(command, _parameter_option_list(
        PRESSURE_HELP, SPEED_HELP, "brake parameter preset: table1 (the paper's Table 1, 4000 N, 40 km/h); table2, "
        "table3: the same values, the base of its pad and disc stiffness studies [default: table1]"))  # fmt: skip


def parameter_options(command):
    """Decorate a click command with the options that set any system's parameters:
    ``--pressure --speed --preset --set --config`` (arguments ``pressure, speed, preset,
    sets, config``; resolve them with :func:`system_values`), in the words of any system
    (:func:`brake_options` has the brake's)."""
    return _decorated(command, _parameter_option_list(
        "the system's quantity pressure (the brake's force p on each pad; N unless a unit is given)",
        "the system's sliding speed (the brake's braking speed v, km/h unless a unit is given)",
        "parameter preset of the system (the brake's: table1, table2, table3)"))  # fmt: skip


def _parameter_option_list(pressure: str, speed: str, preset: str) -> list:
    """``--pressure --speed --preset --set --config`` with the given help texts."""
    return [
        click.option("--pressure", "-p", default=None, help=pressure),
        click.option("--speed", "-v", default=None, help=speed),
        click.option("--preset", default=None, help=preset),
        click.option("--set", "sets", multiple=True, metavar="SYMBOL=VALUE", help=SET_HELP),
        click.option("--config", type=click.Path(path_type=Path), default=None,
                     help="TOML file with run settings and a [parameters] table"),
    ]


def executor_options(command=None, *, items: str = "trajectories",
                     workers: str = "[default: one per CPU]; 0 runs in this process's threads"):  # fmt: skip
    """Decorate a click command with where an ensemble's chunks run: ``--dask --workers
    --chunk-size`` (arguments ``dask, workers, chunk_size``; for
    :func:`~brakevib.ensemble.executor.make_executor`); ``items``: what a chunk holds,
    ``workers``: the default of ``--workers`` in words (``executor_options(items="map
    points", ...)`` for another command's)."""

    def decorate(command):
        options = [
            click.option("--dask", default=None, metavar="tcp://HOST:PORT|local:N",
                         help="run the chunks on a Dask cluster"),
            click.option("--workers", type=int, default=None, help=f"local worker processes {workers}"),
            click.option("--chunk-size", type=int, default=None,
                         help=f"{items} per chunk [default: a few seconds of work]"),
        ]  # fmt: skip
        return _decorated(command, options)

    return decorate if command is None else decorate(command)


def steady_sliding_options(command):
    """Decorate a click command that analyses steady sliding (``stability``, ``uq``) with
    the options of its system and parameters: :func:`brake_options`,
    :func:`system_options`, :func:`friction_options` and ``--formulation`` (argument
    ``formulation``), in that order in its help."""
    return brake_options(system_options()(friction_options(formulation_option(command))))


def load_config(path: Path | None, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """The entries of a TOML config file, checked against :data:`CONFIG_KEYS` and the
    ``extra`` keys (and their TOML types) of one command (``uq``'s ``[uncertain]``)."""
    if path is None:
        return {}
    try:
        data = tomllib.loads(Path(path).read_text())
    except FileNotFoundError:
        raise ConfigError(f"config file {path} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read config file {path}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config file {path} is not valid TOML: {exc}") from None
    for key, value in data.items():
        if key == "friction":
            old = _legacy_friction(value)
            new = (f'friction_law = "{old.law}" and friction_model = "{old.treatment}"' if old else
                   f"friction_law ({', '.join(LAWS)}) and friction_model ({', '.join(TREATMENTS)})")  # fmt: skip
            raise ConfigError(f"config file {path}: key friction is gone: use {new}")
        known = {**CONFIG_KEYS, **(extra or {})}
        if key not in known:
            raise ConfigError(f"config file {path}: unknown key {key!r}; known: {', '.join(known)}")
        if not isinstance(value, known[key]):
            raise ConfigError(f"config file {path}: {key} = {value!r} has the wrong type")
    return data


def parse_assignments(items: list[str] | None, what: str = "--set") -> dict[str, str]:
    """``["k2x=1e7", "v_m=90 km/h"]`` -> ``{"k2x": "1e7", "v_m": "90 km/h"}``."""
    out: dict[str, str] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise ParameterError(f"{what} {item!r}: expected SYMBOL=VALUE, e.g. k2x=1e7")
        out[name.strip()] = value.strip()
    return out


def brake_parameters(
    preset: str | None,
    pressure: str | None,
    speed: str | None,
    sets: list[str] | None,
    config: dict[str, Any] | None = None,
) -> BrakeParameters:
    """Parameters from a preset, then the config's [parameters], then ``--set``, then
    ``--pressure``/``--speed`` (which win). Pressure in N, speed in km/h by default."""
    config = config or {}
    params = BrakeParameters.preset(preset or config.get("preset", "table1"))
    assignments = {k: str(v) for k, v in config.get("parameters", {}).items()}
    assignments.update(parse_assignments(sets))
    for name in ("pressure", "speed"):
        if name in assignments:
            raise ParameterError(f"--set {name}=...: use --{name} for the operating point")
    params = params.with_text(assignments)
    changes = {}
    pressure = pressure if pressure is not None else config.get("pressure")
    speed = speed if speed is not None else config.get("speed")
    if pressure is not None:
        changes["pressure"] = to_si(pressure, name="pressure", si_unit="N")
    if speed is not None:
        changes["speed"] = to_si(speed, name="speed", si_unit="m/s", default_unit="km/h")
    return params.with_(**changes)


def _config_pick(cli_value, config: dict, key: str, default):
    return cli_value if cli_value is not None else config.get(key, default)


def friction_choice(friction_law, friction_model, eps, delta, cfg: dict) -> FrictionLaw:
    """The law from ``--friction-law``/``--friction-model``/``--eps``/``--delta`` (of
    :func:`friction_options`), else the config's ``friction_law``/``friction_model``/
    ``eps``/``delta``, else the defaults (a law or delta left at its default is not
    :attr:`~brakevib.model.friction.FrictionLaw.law_given`: a model with laws of its own
    keeps them)."""
    eps_value = _config_pick(eps, cfg, "eps", None)
    eps_si = None if eps_value is None else to_si(eps_value, name="eps", si_unit="m/s")
    delta_value = _config_pick(delta, cfg, "delta", None)
    delta_si = None if delta_value is None else to_si(delta_value, name="delta", si_unit="s/m")
    law_name = _config_pick(friction_law, cfg, "friction_law", None)  # None: FRICTION_LAW_DEFAULT, not chosen
    model_name = _config_pick(friction_model, cfg, "friction_model", FRICTION_MODEL_DEFAULT)
    return FrictionLaw.of(law_name, model_name, eps_si, delta_si)


def sliding_speed(system, speed) -> dict[str, float]:
    """``{parameter: SI value}`` that ``--speed`` sets for ``system`` other than the brake
    (whose speed :func:`brake_parameters` reads, km/h by default): its
    :attr:`~brakevib.model.system.System.sliding_speed` in its SI unit; ``{}`` for no
    ``--speed``; a system without a sliding speed raises :class:`ParameterError`."""
    if speed is None:
        return {}
    if not system.sliding_speed:
        raise ParameterError(f"--speed: {system.name} has no sliding speed; set its parameters with --set NAME=VALUE")
    name = system.sliding_speed
    return {name: to_si(speed, name="speed", si_unit=system.parameter_unit(name))}


def refuse_set_speed(system, names) -> None:
    """``--set`` of the sliding speed is refused: ``--speed`` sets it."""
    if system.sliding_speed and system.sliding_speed in names:
        raise ParameterError(f"--set {system.sliding_speed}=...: use --speed for the sliding speed "
                             f"({system.parameter_unit(system.sliding_speed)} unless a unit is given)")  # fmt: skip


@dataclass
class SystemValues:
    """A system's parameters as the options give them: ``values`` (SI, by quantity name)
    and the ``options`` of its parameter builder (``friction``, ``formulation``,
    ``preset``) for :meth:`~brakevib.model.system.System.vector`, and the friction law
    (None for a system without one, or a law left at the system's defaults)."""

    system: Any
    values: dict[str, float]
    options: dict[str, Any]
    law: FrictionLaw | None = None
    given: tuple[str, ...] = ()
    """The quantities the user set by name (``--set``, ``--pressure``, ``--speed``), for labels."""

    @property
    def event_driven(self) -> bool:
        return self.law is not None and self.law.event_driven


def system_values(system, *, pressure=None, speed=None, preset=None, sets=(), config=None, friction_law=None,
                  friction_model=None, eps=None, delta=None, formulation=None, speed_si=None,
                  **extra) -> SystemValues:  # fmt: skip
    """The parameters of any ``system`` from the shared options, by its descriptor.

    A config's ``[parameters]``, then ``--set NAME=VALUE`` (any of its quantities, SI
    unless a unit is given), then ``--pressure`` and ``--speed`` (the quantity
    ``pressure`` and the :attr:`~brakevib.model.system.System.sliding_speed`, in their
    user units), which win; ``--preset`` and ``--formulation`` where the system has
    presets and formulations; the friction options where ``friction_law`` is one of its
    packed parameters (``--set delta=...`` is the law's ``--delta`` and wins over it),
    through the builder when it has one, else as packed values; of those only
    ``--friction-model`` for a system with contacts and a friction of its own, and
    ``--friction-model auto`` (the default: its smooth flow) for any other system.
    ``extra`` (a braking stop's ``deceleration``, ``speed_profile``) goes to the builder
    as given; a speed profile, or ``speed_si``, sets the sliding speed (SI) too.
    Anything a system does not take is one :class:`ParameterError` naming it."""
    cfg = load_config(config) if not isinstance(config, dict) else config
    assignments = {k: str(v) for k, v in cfg.get("parameters", {}).items()}
    assignments.update(parse_assignments(sets))
    refuse_set_speed(system, assignments)
    with_friction = "friction_law" in system.parameter_names
    if with_friction and "delta" in assignments:  # the parameter wins over the law's --delta
        delta = assignments.pop("delta")
    flags = (("--friction-law", friction_law), ("--friction-model", friction_model), ("--eps", eps),
             ("--delta", delta))  # fmt: skip
    law = None
    if with_friction:
        if system.build is not None or any(v is not None for _, v in flags) or \
                any(k in cfg for k in ("friction_law", "friction_model", "eps", "delta")):  # fmt: skip
            law = friction_choice(friction_law, friction_model, eps, delta, cfg)
    else:
        if system.contacts is not None and friction_model is not None:
            # a system with contacts and its own friction: only the treatment is a choice
            # (switching or event-driven contact modes, or its smooth right-hand side as written)
            law = FrictionLaw.of(treatment=friction_model)
            flags = flags[:1] + flags[2:]
        elif friction_model == DEFAULT_TREATMENT:  # the default: a system without contacts runs its smooth flow
            flags = flags[:1] + flags[2:]
        for flag, value in flags:
            if value is not None:
                raise ParameterError(f"{flag}: {system.name} has no friction law; set its parameters with --set "
                                     "NAME=VALUE")  # fmt: skip
    options: dict[str, Any] = {}
    for flag, value, choices in (("--preset", preset if preset is not None else cfg.get("preset"), system.presets),
                                 ("--formulation", formulation if formulation is not None else cfg.get("formulation"),
                                  system.formulations)):  # fmt: skip
        if value is None:
            continue
        if not choices:
            raise ParameterError(f"{flag}: {system.name} has none; set its parameters with --set NAME=VALUE")
        if value not in choices:
            raise ParameterError(f"unknown {flag[2:]} {value!r} of {system.name}; known: {', '.join(choices)}")
        options[flag[2:]] = value
    values = {}
    typed: dict[str, str] = {}
    for name in parse_assignments(sets):  # two spellings of one quantity (one entry of a symmetric matrix)
        other = typed.setdefault(system.quantity(name).name, name)
        if other != name:
            raise ParameterError(f"--set {other} and --set {name}: both set {system.quantity(name).name}; give it once")
    for name, text in assignments.items():
        quantity = system.quantity(name)
        values[quantity.name] = quantity.parse(text, what=name)
    pressure = pressure if pressure is not None else cfg.get("pressure")
    if pressure is not None:
        if "pressure" not in system.quantity_names():
            raise ParameterError(f"--pressure: {system.name} has no pressure; set its parameters with --set NAME=VALUE")
        values["pressure"] = system.quantity("pressure").parse(pressure)
    speed = speed if speed is not None else cfg.get("speed")
    if speed is not None:
        if not system.sliding_speed:
            raise ParameterError(f"--speed: {system.name} has no sliding speed; set its parameters with --set "
                                 "NAME=VALUE")  # fmt: skip
        values[system.sliding_speed] = system.quantity(system.sliding_speed).parse(speed, what="speed")
    options.update({k: v for k, v in extra.items() if v is not None})
    if "speed_profile" in options:
        speed_si = options["speed_profile"].initial_speed
    if speed_si is not None:
        values[system.sliding_speed] = float(speed_si)
    if law is not None and law.event_driven and system.contacts is None:
        raise ParameterError(f"--friction-model event: {system.name} has no frictional contacts to treat event-driven")
    # auto on a system without contacts is its smooth flow: nothing to switch
    given = tuple(values)
    if law is not None and with_friction:
        if system.build is not None:  # the builder takes the law
            options["friction"] = law
        else:  # the law, treatment, eps and delta as packed values (a --set delta wins)
            values.setdefault("delta", law.delta)
            values.update(friction_law=law.code, eps=law.eps)
    return SystemValues(system, values, options, law, given)
