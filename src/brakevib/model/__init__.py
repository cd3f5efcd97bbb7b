"""The dynamical systems the package knows, and the one way to name one.

Every algorithm (integration, Lyapunov exponents, orbit diagrams, stability, periodic
orbits, ensembles) takes a :class:`~brakevib.model.system.System`, which carries all it
may ask (:class:`~brakevib.model.system.System`'s numbered list). :func:`get_system`
turns what a user types after ``--system`` into one:

* a built-in name (:data:`BUILTIN`: brake, belt, lorenz, rossler, hopf, coupled);
* ``path/to/file.py:NAME``: the ``System`` called NAME in a Python file of yours;
* ``package.module:NAME``: the ``System`` NAME in an importable module;
* ``path/to/model.toml``: a matrix model file (:mod:`brakevib.model.matrix`: data, never
  code; :func:`load_model`);
* a name an installed package registers in the ``brakevib.systems`` entry-point group
  (``[project.entry-points."brakevib.systems"] duffing = "mypkg.duffing:DUFFING"``).

A plug-in file or module is Python code that brakevib imports and runs, with your
permissions: use only files you trust. See ``docs/systems.md`` for a system of your own
(a Duffing oscillator in one file).
"""

from __future__ import annotations

import importlib
from pathlib import Path

from .._lazy import lazy_exports
from ..errors import ParameterError

_export, _exported = lazy_exports(globals(), {
    ".belt": ("BELT",), ".brake": ("BRAKE",), ".coupled": ("COUPLED",), ".hopf": ("HOPF",), ".lorenz": ("LORENZ",),
    ".rossler": ("ROSSLER",), ".system": ("FastPath", "RunSettings", "System"), ".quantity": ("Quantity",),
})  # fmt: skip

BUILTIN = {
    "brake": "brakevib.model.brake:BRAKE",
    "belt": "brakevib.model.belt:BELT",
    "lorenz": "brakevib.model.lorenz:LORENZ",
    "rossler": "brakevib.model.rossler:ROSSLER",
    "hopf": "brakevib.model.hopf:HOPF",
    "coupled": "brakevib.model.coupled:COUPLED",
}
"""The built-in systems: name -> ``module:ATTRIBUTE`` (imported on first use)."""

DEFAULT_SYSTEM = "brake"
"""The system of a command without ``--system``."""

ENTRY_POINTS = "brakevib.systems"
"""The entry-point group where installed packages register systems."""

SYSTEM_HELP = ("system: " + ", ".join(BUILTIN) + ", a matrix model file MODEL.toml, or your own as FILE.py:NAME "
               "or package.module:NAME (Python that brakevib imports and runs: trust it)")  # fmt: skip
"""The help of every command's ``--system``."""

_LOADED: dict[str, object] = {}


def __getattr__(name: str):
    return _systems() if name == "SYSTEMS" else _export(name)


def __dir__() -> list[str]:
    return sorted(set(_exported()) | {"SYSTEMS"})


def _systems() -> dict:
    """``SYSTEMS``: the built-in systems by name (imports every one)."""
    return {name: get_system(name) for name in BUILTIN}


def _plugins() -> dict[str, object]:
    from importlib.metadata import entry_points

    return {ep.name: ep for ep in entry_points(group=ENTRY_POINTS)}


def _attribute(module, name: str, where: str):
    from .system import System

    try:
        value = getattr(module, name)
    except AttributeError:
        raise ParameterError(f"--system {where}: no {name!r} in it") from None
    if not isinstance(value, System):
        raise ParameterError(f"--system {where}: {name} is a {type(value).__name__}, not a brakevib System")
    return value


def _cache_by_module(module) -> None:
    """Key the numba disk cache of the kernels defined in ``module`` by its module name as
    well as its file. numba names a cache entry after the source file only, while the
    cached code names the module it was compiled in: one file loaded under two module
    names (``file.py:NAME`` here, ``import file`` elsewhere) would find the other's
    entries and fail to import a module of that name. For a module imported by its
    file's name the key is numba's own."""
    import sys

    from numba.core.caching import IndexDataCacheFile

    for value in list(vars(module).values()):
        cache, func = getattr(value, "_cache", None), getattr(value, "py_func", None)
        if func is None or getattr(func, "__module__", None) != module.__name__ or not hasattr(cache, "_cache_file"):
            continue
        base = cache._impl.get_filename_base(f"{module.__name__}.{func.__qualname__}", getattr(sys, "abiflags", ""))
        cache._cache_file = IndexDataCacheFile(cache_path=cache._cache_path, filename_base=base,
                                               source_stamp=cache._impl.locator.get_source_stamp())  # fmt: skip


def _from_file(path: str, name: str, spec: str):
    import importlib.util
    import sys

    file = Path(path).expanduser()
    if not file.is_file():
        raise ParameterError(f"--system {spec}: no file {str(file)!r}")
    import hashlib

    digest = hashlib.sha1(str(file.resolve()).encode()).hexdigest()[:12]
    module_name = f"brakevib_plugin_{file.stem}_{digest}"
    if module_name in sys.modules:
        return _attribute(sys.modules[module_name], name, spec)
    loader = importlib.util.spec_from_file_location(module_name, file)
    if loader is None or loader.loader is None:
        raise ParameterError(f"--system {spec}: {str(file)!r} is not a Python file")
    module = importlib.util.module_from_spec(loader)
    sys.modules[module_name] = module  # numba's cache and pickling find the module by name
    try:
        loader.loader.exec_module(module)
    except Exception as exc:  # a user's file: its own error, in one line
        del sys.modules[module_name]
        where = f"{exc.__class__.__name__}: {exc}".splitlines()[0]
        raise ParameterError(f"--system {spec}: importing {str(file)!r} failed: {where}") from None
    _cache_by_module(module)
    return _attribute(module, name, spec)


def _from_module(module_name: str, name: str, spec: str):
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ParameterError(f"--system {spec}: cannot import {module_name!r} ({exc})") from None
    except Exception as exc:
        where = f"{exc.__class__.__name__}: {exc}".splitlines()[0]
        raise ParameterError(f"--system {spec}: importing {module_name!r} failed: {where}") from None
    _cache_by_module(module)
    return _attribute(module, name, spec)


def get_system(spec: str):
    """The :class:`~brakevib.model.system.System` ``spec`` names (module docstring); a
    bad spec raises :class:`ParameterError` in one line."""
    if not isinstance(spec, str) or not spec.strip():
        raise ParameterError(f"--system {spec!r}: expected a name, FILE.py:NAME or package.module:NAME")
    spec = spec.strip()
    if spec in _LOADED:
        return _LOADED[spec]
    if spec in BUILTIN:
        module, _, name = BUILTIN[spec].partition(":")
        system = getattr(importlib.import_module(module), name)
    elif spec.lower().endswith(".toml"):
        system = load_model(spec)
        if system.origin in _LOADED:  # the same file by another path: one system
            system = _LOADED[system.origin]
        _LOADED[system.origin] = system
    elif ":" in spec:
        where, _, name = spec.rpartition(":")
        if not name.isidentifier():
            raise ParameterError(f"--system {spec}: {name!r} is not a Python name")
        if where.endswith(".py") or "/" in where or "\\" in where:
            system = _from_file(where, name, spec)
        else:
            system = _from_module(where, name, spec)
    else:
        plugins = _plugins()
        if spec not in plugins:
            known = ", ".join(list(BUILTIN) + sorted(plugins))
            raise ParameterError(f"unknown system {spec!r}; known: {known}, or FILE.py:NAME / package.module:NAME")
        try:
            system = plugins[spec].load()
        except Exception as exc:
            raise ParameterError(f"--system {spec}: the installed plug-in failed to load ({exc})") from None
        import sys

        if plugins[spec].module in sys.modules:
            _cache_by_module(sys.modules[plugins[spec].module])
        from .system import System

        if not isinstance(system, System):
            raise ParameterError(f"--system {spec}: the plug-in gives a {type(system).__name__}, not a brakevib System")
    if not system.origin and spec not in BUILTIN and not _is_builtin(system):
        object.__setattr__(system, "origin", spec)  # where a spawned worker finds it again
    _LOADED[spec] = system
    return system


def load_model(path) -> "System":
    """The :class:`~brakevib.model.system.System` of the matrix model file ``path``
    (:mod:`brakevib.model.matrix`); its :attr:`~brakevib.model.system.System.origin` is
    the file's absolute path. A bad file raises one :class:`ParameterError` line."""
    from .matrix import load_model as load

    return load(path)


def _is_builtin(system) -> bool:
    """Whether ``system`` is a built-in one (a plug-in may re-export it): its spec stays
    its name."""
    import sys

    module, _, attribute = BUILTIN.get(system.name, "").partition(":")
    return getattr(sys.modules.get(module), attribute, None) is system


def system_names() -> list[str]:
    """The names ``--system`` takes without a path: built-in and installed plug-ins."""
    return list(BUILTIN) + sorted(n for n in _plugins() if n not in BUILTIN)


__all__ = ["BELT", "BRAKE", "BUILTIN", "COUPLED", "DEFAULT_SYSTEM", "ENTRY_POINTS", "FastPath", "HOPF", "LORENZ", "Quantity",
           "ROSSLER", "RunSettings", "SYSTEMS", "SYSTEM_HELP", "System", "get_system", "load_model", "system_names"]  # fmt: skip
