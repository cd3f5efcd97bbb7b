"""What several commands parse alike: the brake's parameters from presets, options,
``--set SYMBOL=VALUE`` and a TOML config file, with units at this boundary only."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import click

from ..errors import ConfigError, ParameterError
from ..model.friction import FrictionLaw
from ..model.parameters import BrakeParameters
from ..units import to_si

CONFIG_KEYS = {
    "preset": str, "pressure": (int, float, str), "speed": (int, float, str), "duration": (int, float, str),
    "dt": (int, float, str), "sample_rate": (int, float, str), "friction": str, "eps": (int, float, str),
    "formulation": str, "initial": str, "method": str, "parameters": dict, "perturb": dict,
    "friction_law": str, "friction_model": str, "delta": (int, float, str), "deceleration": (int, float, str),
    "rtol": (int, float, str), "system": str, "speed_profile": str,
}  # fmt: skip
"""Keys a config file may hold, and their TOML types."""

PRESSURE_HELP = "brake force p on each pad; N unless a unit is given ('4 kN')"
SPEED_HELP = "braking speed v; km/h unless a unit is given ('11 m/s')"
SET_HELP = "set a parameter by the paper's symbol, SI unless a unit is given: k2x=1e7, 'v_m=90 km/h' (repeatable)"



def brake_options(command):
    """Decorate a click command with the options that choose the brake's parameters:
    ``--pressure --speed --preset --set --config`` (arguments ``pressure, speed, preset,
    sets, config``)."""
    options = [
        click.option("--pressure", "-p", default=None, help=PRESSURE_HELP),
        click.option("--speed", "-v", default=None, help=SPEED_HELP),
        click.option("--preset", default=None, help="parameter preset: table1, table2, table3 [default: table1]"),
        click.option("--set", "sets", multiple=True, metavar="SYMBOL=VALUE", help=SET_HELP),
        click.option("--config", type=click.Path(path_type=Path), default=None,
                     help="TOML file with run settings and a [parameters] table"),
    ]  # fmt: skip
    for option in reversed(options):
        command = option(command)
    return command


def load_config(path: Path | None) -> dict[str, Any]:
    """The entries of a TOML config file, checked against :data:`CONFIG_KEYS`."""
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
        if key not in CONFIG_KEYS:
            raise ConfigError(f"config file {path}: unknown key {key!r}; known: {', '.join(CONFIG_KEYS)}")
        if not isinstance(value, CONFIG_KEYS[key]):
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


def friction_choice(friction, friction_law, friction_model, eps, delta, cfg: dict) -> FrictionLaw:
    """The law from ``--friction-law``/``--friction-model``/``--eps``/``--delta`` (or the
    deprecated ``--friction`` with a legacy name such as ``sgn``, ``tanh``, ``coulomb``)."""
    eps_value = _config_pick(eps, cfg, "eps", None)
    eps_si = None if eps_value is None else to_si(eps_value, name="eps", si_unit="m/s")
    delta_value = _config_pick(delta, cfg, "delta", None)
    delta_si = None if delta_value is None else to_si(delta_value, name="delta", si_unit="s/m")
    legacy = _config_pick(friction, cfg, "friction", None)
    law_name = _config_pick(friction_law, cfg, "friction_law", None)
    model_name = _config_pick(friction_model, cfg, "friction_model", None)
    if legacy is not None:
        base = FrictionLaw.named(legacy)
        law_name = law_name or base.law
        model_name = model_name or base.treatment
    return FrictionLaw.of(law_name or "cubic", model_name or "sgn", eps_si, delta_si)
