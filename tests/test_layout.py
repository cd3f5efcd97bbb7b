"""The layout that shows the architecture, checked on the source (parsed with ``ast``,
nothing imported):

1. no system names outside ``model/``: algorithms, sweeps, stores, the CLI and the
   explorer ask the :class:`~brakevib.model.system.System` descriptor, never its name;
2. no ``isinstance`` / ``issubclass`` on problem classes (``...Problem``);
3. ``tests/`` folders mirror the packages of ``src/brakevib``;
4. the CLI has no import cycle.

What counts as a system name *in code* (rule 1), so that help texts, docstrings and the
other meanings of a word are left alone: a string literal naming a built-in system
(:data:`SYSTEM_NAMES`)

* compared (``==``, ``!=``, ``in``, ``not in``) with an expression that holds a system's
  identity: a variable or attribute called ``name``, ``system``, ``system_name``,
  ``spec``, ``origin`` or ending in ``_system``, or the entry of that name of a mapping
  (``attrs["system"]``, ``attrs.get("system")``): ``system.name == "brake"``,
  ``system_name in ("belt", "hopf")``; a comparison with anything else, such as a
  bifurcation's ``kind == "hopf"`` (a Hopf point, not the hopf system), is not one;
* a key of a dict literal, or a subscript, with a system name: a name-keyed table
  (``{"brake": ..., "belt": ...}``, ``SETTINGS["belt"]``); ``"hopf"`` alone as a key
  is a bifurcation kind (``{"hopf": ..., "fold": ...}``) and counts only beside another
  system name; likewise a tuple, list or set literal of two system names or more (a
  list of systems: ``("brake", "belt")``, not ``("hopf", "fold")``);
* the value of an identity entry or argument (``{"system": "brake"}``,
  ``system="belt"``), or any argument of a call (``get_system("lorenz")``,
  ``Spec("brake", ...)``, ``option(default="brake")``): code that picks a system by
  name (``"hopf"`` as a positional argument is a bifurcation kind: ``Special("hopf", ...)``);
* an identifier ``is_brake``, ``is_belt``, ... anywhere.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "brakevib"
TESTS = ROOT / "tests"

SYSTEM_NAMES = {"brake", "belt", "lorenz", "rossler", "hopf", "coupled"}
"""The built-in systems (``model.BUILTIN``), as string literals."""

IDENTITY = {"name", "system", "system_name", "spec", "origin"}
"""Names of variables and attributes that hold a system's identity."""

NOT_A_TEST_OF_A_PACKAGE = {"plugins", "pinned", "__pycache__"}
"""tests/ folders that mirror no package: users' plug-ins, the bit-for-bit pins."""


def _sources(outside: str | None = None):
    for path in sorted(PACKAGE.rglob("*.py")):
        relative = path.relative_to(PACKAGE)
        if outside and relative.parts[0] == outside:
            continue
        yield relative, ast.parse(path.read_text(), filename=str(path))


def _string(node: ast.AST) -> str | None:
    return node.value if isinstance(node, ast.Constant) and isinstance(node.value, str) else None


def _strings(node: ast.AST) -> set[str]:
    """String literals of ``node``: itself, or the items of a tuple, list or set."""
    if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
        return {s for item in node.elts if (s := _string(item)) is not None}
    s = _string(node)
    return {s} if s is not None else set()


def _identity_word(word: str | None) -> bool:
    return word is not None and (word in IDENTITY or word.endswith("_system"))


def _identity(node: ast.AST) -> bool:
    """Whether ``node`` holds a system's identity: a variable or attribute of such a
    name, or such an entry of a mapping (``attrs["system"]``, ``attrs.get("system")``)."""
    if isinstance(node, ast.Subscript):
        return _identity_word(_string(node.slice))
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "get" and node.args:
        return _identity_word(_string(node.args[0]))
    word = node.id if isinstance(node, ast.Name) else node.attr if isinstance(node, ast.Attribute) else None
    return _identity_word(word)


def _table_keys(keys: set[str]) -> set[str]:
    """The system names among the keys of a table (``hopf`` alone is a bifurcation kind)."""
    found = keys & SYSTEM_NAMES
    return found if found - {"hopf"} else set()


def system_names_in_code(tree: ast.AST) -> list[tuple[int, str]]:
    """(line, what) for every use of a system name in code (module docstring's rules)."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            operands = [node.left, *node.comparators]
            names = set().union(*(_strings(o) for o in operands)) & SYSTEM_NAMES
            if names and any(_identity(o) for o in operands):
                found.append((node.lineno, f"compares a system's identity with {sorted(names)}"))
        elif isinstance(node, ast.Dict):
            keys = _table_keys({s for k in node.keys if k is not None and (s := _string(k)) is not None})
            if keys:
                found.append((node.lineno, f"a table keyed by system names {sorted(keys)}"))
            for k, v in zip(node.keys, node.values):
                if k is not None and _identity_word(_string(k)) and _string(v) in SYSTEM_NAMES:
                    found.append((node.lineno, f"names the system {_string(v)!r}"))
        elif isinstance(node, (ast.Tuple, ast.List, ast.Set)):
            names = _table_keys(_strings(node))
            if len(names) >= 2:
                found.append((node.lineno, f"a list of systems {sorted(names)}"))
        elif isinstance(node, ast.Subscript):
            keys = _strings(node.slice) & SYSTEM_NAMES - {"hopf"}
            if keys:
                found.append((node.lineno, f"looks up {sorted(keys)} by name"))
        elif isinstance(node, ast.Call):
            func = node.func
            called = func.id if isinstance(func, ast.Name) else func.attr if isinstance(func, ast.Attribute) else ""
            for arg in node.args:
                if _string(arg) in SYSTEM_NAMES - {"hopf"}:
                    found.append((node.lineno, f"{called}(..., {_string(arg)!r}, ...)"))
            for kw in node.keywords:
                value = _string(kw.value)
                if value in SYSTEM_NAMES and (value != "hopf" or _identity_word(kw.arg) or kw.arg == "default"):
                    found.append((node.lineno, f"{called}({kw.arg}={value!r})"))
            if called in ("isinstance", "issubclass") and len(node.args) == 2:
                classes = node.args[1].elts if isinstance(node.args[1], ast.Tuple) else [node.args[1]]
                for c in classes:
                    word = c.id if isinstance(c, ast.Name) else c.attr if isinstance(c, ast.Attribute) else ""
                    if word.endswith("Problem"):
                        found.append((node.lineno, f"{called}(..., {word})"))
        word = getattr(node, "id", None) or getattr(node, "attr", None) or getattr(node, "arg", None)
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            word = node.name
        if isinstance(word, str) and any(word == f"is_{n}" for n in SYSTEM_NAMES):
            found.append((node.lineno, f"the identifier {word}"))
    return sorted(set(found))


def test_the_rule_finds_what_it_should_and_nothing_else():
    flagged = """
if system.name == "brake": pass
if system_name in ("belt", "lorenz"): pass
if self.system == "coupled": pass
SETTINGS = {"brake": 1, "belt": 2}
x = RUN["rossler"]
s = get_system("lorenz")
if is_brake: pass
isinstance(problem, BrakeProblem)
isinstance(problem, (stability.BeltProblem, int))
if attrs.get("system") == "brake": pass
SYSTEMS = ("brake", "belt")
meta = {"system": "rossler"}
spec = Spec("brake", 1)
option("--system", default="hopf")
"""
    legitimate = '''
"""brake, belt and hopf in a docstring"""
HELP = "brake (the disc brake) or belt"
if kind == "hopf": pass
LABELS = {"hopf": "Hopf point", "fold": "fold of cycles"}
label = LABELS["hopf"]
KINDS = ("hopf", "fold", "period-doubling")
point = Special("hopf", 0.0)
info = {"start": "hopf"}
if law == "coulomb" or name == "pressure": pass
isinstance(value, Quantity)
s = get_system(spec)
'''
    assert len({line for line, _ in system_names_in_code(ast.parse(flagged))}) == 14
    assert system_names_in_code(ast.parse(legitimate)) == []


def test_no_system_names_outside_model():
    """Everything but model/ asks the descriptor (``System``), never the name."""
    found = [f"src/brakevib/{path}:{line}: {what}" for path, tree in _sources(outside="model")
             for line, what in system_names_in_code(tree)]  # fmt: skip
    assert not found, f"{len(found)} uses of system names outside model/:\n" + "\n".join(found)


def _packages() -> set[str]:
    return {p.name for p in PACKAGE.iterdir() if p.is_dir() and (p / "__init__.py").exists()}


def test_tests_folders_mirror_the_packages():
    """A tests/ folder per package of src/brakevib (tests/model for brakevib.model, ...),
    and none for a package that does not exist; tests of the top-level modules and
    of the whole (start-up, docs, README, packaging, a new system, this layout) sit at
    the top of tests/."""
    folders = {p.name for p in TESTS.iterdir() if p.is_dir() and not p.name.startswith(".")}
    folders -= NOT_A_TEST_OF_A_PACKAGE
    assert folders <= _packages(), f"tests/ folders without a package: {sorted(folders - _packages())}"
    assert _packages() <= folders, f"packages without a tests/ folder: {sorted(_packages() - folders)}"
    modules = {p.stem for p in PACKAGE.glob("*.py")}
    whole = {"startup", "docs", "readme", "packaging", "new_system", "layout"}
    for test in TESTS.glob("test_*.py"):
        subject = test.stem.removeprefix("test_")
        assert subject in modules | whole, f"{test.name} tests no top-level module; move it to its package's folder"


def _cli_imports() -> dict[str, set[str]]:
    """cli module -> the cli modules it imports, at the top or inside functions
    (``from .x import``, ``from . import x``, ``from brakevib.cli.x import``)."""
    graph = {}
    cli = PACKAGE / "cli"
    names = {p.stem for p in cli.glob("*.py")}
    for path in cli.glob("*.py"):
        imported = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                module = node.module or ""
                if node.level == 1:
                    targets = [module] if module else [a.name for a in node.names]
                elif node.level == 0 and module.startswith("brakevib.cli."):
                    targets = [module.removeprefix("brakevib.cli.")]
                else:
                    continue
                imported |= {t.split(".")[0] for t in targets} & names
            elif isinstance(node, ast.Import):
                imported |= {a.name.removeprefix("brakevib.cli.") for a in node.names
                             if a.name.startswith("brakevib.cli.")} & names  # fmt: skip
        graph[path.stem] = imported - {path.stem}
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_cli_has_no_import_cycle():
    """The command modules never import cli.main (its LazyGroup attaches them from
    COMMANDS), nor each other in a circle: shared parsing lives in options modules."""
    graph = _cli_imports()
    assert "main" not in set().union(*graph.values()), "a command module imports cli.main"
    assert _cycles(graph) == []
