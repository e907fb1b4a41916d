"""The import rule of docs/architecture.md, checked on the source: every import statement of
every module in simplugin/ and bus_adapters/ (function-level ones included), read with ast.

* no chain of imports leads from a module back to itself (``if TYPE_CHECKING:`` imports,
  which never run, are left out of this one only);
* bus_adapters never imports simplugin; its bottom modules (values, errors, codes) import
  nothing of either package but values;
* simplugin imports from bus_adapters only its values (the package's API, values, errors,
  updates), never a wire codec or code table; the commands may also drive the host emulator;
* the pure modules (time, sun, sky, lighting, weather, frame, settings, ...) reach no GL:
  not moderngl or glfw, not simplugin.render, the HUD, the window or the loops, through any
  chain of imports;
* the render package does not import the loops, the commands or the CLI above it.

And the weather code on the wire is the bus's own table, not the texture's row order.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("simplugin", "bus_adapters")

BOTTOM = {"bus_adapters.values", "bus_adapters.errors", "bus_adapters.codes"}
# what simplugin may import of bus_adapters (values and the opening API, no wire tables)
BUS_API = {"bus_adapters", "bus_adapters.values", "bus_adapters.errors", "bus_adapters.updates"}
BUS_API_COMMANDS = BUS_API | {"bus_adapters.emulator"}  # `simplugin demo/host/timelapse`
PURE = {
    "simplugin.ambient",
    "simplugin.ambient.figures",
    "simplugin.ambient.provider",
    "simplugin.ambient.rows",
    "simplugin.ambient.table",
    "simplugin.clock",
    "simplugin.clock_rate",
    "simplugin.cliargs",
    "simplugin.colour",
    "simplugin.errors",
    "simplugin.frame",
    "simplugin.lighting",
    "simplugin.settings",
    "simplugin.settings.checks",
    "simplugin.settings.sections",
    "simplugin.simulation",
    "simplugin.sky",
    "simplugin.sky.atmosphere",
    "simplugin.sky.dome",
    "simplugin.sky.lut",
    "simplugin.sky.model",
    "simplugin.sky.oracle",
    "simplugin.state",
    "simplugin.sun",
    "simplugin.sun.keyframes",
    "simplugin.sun.light",
    "simplugin.sun.position",
    "simplugin.timeofday",
    "simplugin.weather",
}
GL = ("moderngl", "glfw", "simplugin.render", "simplugin.hud", "simplugin.window")
ABOVE_RENDER = (
    "simplugin.frameloop",
    "simplugin.plugin",
    "simplugin.app",
    "simplugin.simulation",
    "simplugin.window",
    "simplugin.commands",
    "simplugin.cli",
)


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            rel = path.relative_to(ROOT).with_suffix("")
            parts = list(rel.parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


MODULES = _modules()


def _is_type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING"
    )


def _walk(node: ast.AST, typing_only: bool = False) -> Iterator[tuple[ast.AST, bool]]:
    for child in ast.iter_child_nodes(node):
        if isinstance(child, ast.If) and _is_type_checking(child):
            for sub in child.body:
                yield sub, True
                yield from _walk(sub, True)
            for sub in child.orelse:
                yield sub, typing_only
                yield from _walk(sub, typing_only)
            continue
        yield child, typing_only
        yield from _walk(child, typing_only)


def _resolve(module: str, node: ast.ImportFrom) -> list[str]:
    is_pkg = MODULES[module].name == "__init__.py"
    if node.level:
        base = module.split(".")
        base = base if is_pkg else base[:-1]
        base = base[: len(base) - (node.level - 1)]
        prefix = ".".join(base + ([node.module] if node.module else []))
    else:
        prefix = node.module or ""
    names = []
    for alias in node.names:
        sub = f"{prefix}.{alias.name}"
        names.append(sub if sub in MODULES else prefix)
    return names


def imports_of(module: str) -> list[tuple[str, int, bool]]:
    """(imported module, line, only under TYPE_CHECKING) for every import in ``module``."""
    tree = ast.parse(MODULES[module].read_text(), str(MODULES[module]))
    found = []
    for node, typing_only in _walk(tree):
        if isinstance(node, ast.Import):
            found += [(a.name, node.lineno, typing_only) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            found += [(n, node.lineno, typing_only) for n in _resolve(module, node)]
    return found


def _targets(importer: str, name: str) -> list[str]:
    """The modules an import runs: the module and the packages above it that are not
    also above the importer (importing a sibling does not re-enter one's own package)."""
    parts = name.split(".")
    own = importer.split(".")
    out = []
    for i in range(1, len(parts) + 1):
        target = ".".join(parts[:i])
        if i < len(parts) and own[:i] == parts[:i]:
            continue
        out.append(target)
    return out


def graph(runtime_only: bool) -> dict[str, set[str]]:
    g: dict[str, set[str]] = {m: set() for m in MODULES}
    for m in MODULES:
        for name, _, typing_only in imports_of(m):
            if runtime_only and typing_only:
                continue
            for t in _targets(m, name):
                if t != m:
                    g[m].add(t)
    return g


def _reachable(g: dict[str, set[str]], start: str) -> dict[str, str]:
    """module -> the module that first imported it, for all reachable from ``start``."""
    seen = {start: ""}
    todo = [start]
    while todo:
        m = todo.pop()
        for t in sorted(g.get(m, ())):
            if t not in seen:
                seen[t] = m
                todo.append(t)
    return seen


def _chain(seen: dict[str, str], end: str) -> str:
    path = [end]
    while seen[path[-1]]:
        path.append(seen[path[-1]])
    return " -> ".join(reversed(path))


def _under(name: str, prefixes) -> bool:
    return any(name == p or name.startswith(p + ".") for p in prefixes)


def test_the_walk_sees_function_level_and_relative_imports():
    found = {n for n, _, _ in imports_of("simplugin.commands.demo")}
    assert "simplugin.frameloop" in found  # `from ..frameloop import` inside run()
    assert "bus_adapters.emulator" in found
    typed = {n for n, _, t in imports_of("simplugin.budget.policies") if t}
    assert typed == {"simplugin.budget.monitor"}


def test_no_import_cycles():
    g = graph(runtime_only=True)
    cycles = []
    for m in sorted(g):
        seen = _reachable(g, m)
        for t in g[m]:
            if t in seen and m in _reachable(g, t):
                back = _reachable(g, t)
                cycles.append(f"{m} -> {_chain(back, m)}")
                break
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_bus_adapters_never_imports_simplugin():
    bad = [
        f"{m}:{line} imports {name}"
        for m in MODULES
        if m.startswith("bus_adapters")
        for name, line, _ in imports_of(m)
        if _under(name, ("simplugin",))
    ]
    assert not bad, "\n".join(bad)


def test_the_bottom_modules_import_only_the_values():
    bad = [
        f"{m}:{line} imports {name}"
        for m in BOTTOM
        for name, line, _ in imports_of(m)
        if _under(name, PACKAGES) and name != "bus_adapters.values"
    ]
    assert not bad, "\n".join(bad)


def test_simplugin_imports_bus_values_not_wire_tables():
    bad = []
    for m in MODULES:
        if not m.startswith("simplugin"):
            continue
        allowed = BUS_API_COMMANDS if _under(m, ("simplugin.commands",)) else BUS_API
        for name, line, _ in imports_of(m):
            if _under(name, ("bus_adapters",)) and name not in allowed:
                bad.append(f"{m}:{line} imports {name}")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("module", sorted(PURE))
def test_pure_modules_reach_no_gl(module):
    seen = _reachable(graph(runtime_only=True), module)
    gl = sorted(t for t in seen if _under(t, GL))
    assert not gl, f"{module} reaches GL: " + "; ".join(_chain(seen, t) for t in gl)


def test_render_does_not_import_upwards():
    bad = [
        f"{m}:{line} imports {name}"
        for m in MODULES
        if _under(m, ("simplugin.render",))
        for name, line, _ in imports_of(m)
        if _under(name, ABOVE_RENDER)
    ]
    assert not bad, "\n".join(bad)


def test_architecture_doc_names_every_module():
    """docs/architecture.md's module picture matches the code: every module is named."""
    text = (ROOT / "docs" / "architecture.md").read_text()
    missing = []
    for m, path in MODULES.items():
        rel = path.relative_to(ROOT).as_posix()
        shown = rel[: -len("/__init__.py")] + "/" if rel.endswith("/__init__.py") else rel
        if not _under(m, ("simplugin.commands", "simplugin.scene.airport", "simplugin.importers")):
            folder = path.parent.relative_to(ROOT).as_posix() + "/"
            in_its_row = folder in text and f"`{path.name}`" in text  # `pkg/`: `a.py`, `b.py`
            if shown not in text and rel not in text and not in_its_row:
                missing.append(rel)
    assert not missing, "docs/architecture.md does not name: " + ", ".join(missing)


# ---------------------------------------------------------------- the weather code on the wire


def test_weather_wire_codes_do_not_follow_the_texture_rows(monkeypatch):
    from bus_adapters.canaerospace import CanAerospaceProfile
    from bus_adapters.codes import WEATHER_CODES
    from bus_adapters.emulator import HostWeather, _CanLink
    from bus_adapters.nmea import decode_sentence, sentence
    from bus_adapters.values import CONDITIONS, Weather
    from simplugin import state

    assert WEATHER_CODES == {"clear": 0, "overcast": 1, "rain": 2, "snow": 3, "fog": 4}
    assert set(WEATHER_CODES) == set(CONDITIONS) == set(state.WEATHERS)
    # the renderer reorders its ambient texture rows: the wire must not notice
    monkeypatch.setattr(state, "WEATHERS", tuple(reversed(state.WEATHERS)))
    assert state.texture_row("clear") == 4
    profile = CanAerospaceProfile()
    for name, code in WEATHER_CODES.items():
        fid, data = profile.encode("weather", 1, condition=code, intensity=50, cloud_cover=50)
        (u,) = profile.decode(fid, data).updates
        assert u.condition == name
        (u,) = decode_sentence(sentence(f"PSIMW,{code},0.5,,")).updates
        assert u.condition == name
    # and the emulator (the host side) sends the table's code, whatever the rows
    sent = []

    class Bus:
        def send(self, msg, timeout=None):
            sent.append(msg)

    link = _CanLink("can://virtual/arch-test", {"bus_factory": lambda **kw: Bus()})
    for name, code in WEATHER_CODES.items():
        sent.clear()
        link.send_weather(HostWeather(weather=Weather(name)))
        (msg,) = [m for m in sent if m.arbitration_id == link.profile.id_of("weather")]
        assert msg.data[4] == code  # byte 4: the condition, after the 4-byte header


# ---------------------------------------------------------------- sizes (issue 14)

MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 80
# The remaining exceptions, each with the issue that will split it. This list may only
# shrink: an entry that is no longer over its limit fails the test too, so it is removed.
LONG_MODULES: dict[str, str] = {}
LONG_FUNCTIONS: dict[str, str] = {}


def _sizes() -> tuple[dict[str, int], dict[str, int]]:
    """Lines per module, and lines per function ('path:name', the longest of a name)."""
    modules, functions = {}, {}
    for path in MODULES.values():
        rel = path.relative_to(ROOT).as_posix()
        text = path.read_text()
        modules[rel] = len(text.splitlines())
        for node in ast.walk(ast.parse(text, rel)):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n = node.end_lineno - node.lineno + 1 + len(node.decorator_list)
                key = f"{rel}:{node.name}"
                functions[key] = max(functions.get(key, 0), n)
    return modules, functions


def test_sizes_are_measured():
    """The measure itself: this file's own length, and a function of known length."""
    modules, functions = _sizes()
    assert modules["simplugin/app.py"] == len((ROOT / "simplugin/app.py").read_text().splitlines())
    src = (ROOT / "simplugin/timeofday.py").read_text()
    fn = next(
        n for n in ast.parse(src).body if isinstance(n, ast.FunctionDef) and n.name == "parse_hhmm"
    )
    assert functions["simplugin/timeofday.py:parse_hhmm"] == fn.end_lineno - fn.lineno + 1 + len(
        fn.decorator_list
    )
    assert len(modules) == len(MODULES) > 100


def test_no_module_over_500_lines():
    modules, _ = _sizes()
    over = {m: n for m, n in modules.items() if n > MAX_MODULE_LINES}
    new = sorted(f"{m} ({n} lines)" for m, n in over.items() if m not in LONG_MODULES)
    assert not new, f"modules over {MAX_MODULE_LINES} lines: " + ", ".join(new)
    fixed = sorted(m for m in LONG_MODULES if m not in over)
    assert not fixed, "no longer over the limit, remove from LONG_MODULES: " + ", ".join(fixed)


def test_no_function_over_80_lines():
    _, functions = _sizes()
    over = {f: n for f, n in functions.items() if n > MAX_FUNCTION_LINES}
    new = sorted(f"{f} ({n} lines)" for f, n in over.items() if f not in LONG_FUNCTIONS)
    assert not new, f"functions over {MAX_FUNCTION_LINES} lines: " + ", ".join(new)
    fixed = sorted(f for f in LONG_FUNCTIONS if f not in over)
    assert not fixed, "no longer over the limit, remove from LONG_FUNCTIONS: " + ", ".join(fixed)
