"""The import layers: every module has its place in one order, no module imports a layer
above its own, no two modules import each other (directly or round a circle), and no private
name crosses a module wall.

Imports inside functions and under ``TYPE_CHECKING`` count: a deferred import is still an
arrow. The order, bottom to top, is :data:`LAYERS`; a package is placed whole (its modules
share its layer), a flat module by its name. A module placed nowhere fails the test.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import dynscale

PACKAGE = Path(dynscale.__file__).resolve().parent

#: Bottom to top. "" is the package's namespace (``dynscale``): it re-exports the core and
#: the optimizer, so it sits above them and below the layers that use it.
LAYERS: tuple[tuple[str, frozenset[str]], ...] = tuple(
    (name, frozenset(members))
    for name, members in (
        (
            "base",
            {
                "errors",
                "_checks",
                "_choices",
                "_cpus",
                "_files",
                "_lazy",
                "_memory",
                "_numba",
                "_progress",
                "quantities",
                "robot_names",
            },
        ),
        ("models", {"model", "compliance", "robots", "trajectory", "_roots", "intervals"}),
        ("dynamics", {"jets", "polynomials", "limits", "feasible", "motion", "paper", "plant"}),
        (
            "scaling",
            {
                "_problem",
                "_rows",
                "coulomb",
                "damping",
                "uncertainty",
                "scaling",
                "certify",
                "simulation",
                "verification",
                "corners",
                "result_text",
            },
        ),
        ("timing", {"timing"}),
        ("namespace", {""}),
        ("io", {"io"}),
        ("jobs", {"jobs"}),
        ("sweep", {"sweep"}),
        ("plots", {"plots"}),
        ("report", {"report"}),
        ("cli", {"cli"}),
    )
)
CORE = {"base", "models", "dynamics", "scaling"}

#: Arrows up that are still to be removed, each with why it is there: it must still exist,
#: so that a removed one is deleted here. None are left.
KNOWN_UP: dict[tuple[str, str], str] = {}
#: Circles still to be broken, likewise. None are left.
KNOWN_CIRCLES: dict[frozenset[str], str] = {}


def _modules() -> dict[str, Path]:
    """Dotted names below dynscale (without the prefix; "" for the package) → file."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> list[tuple[str, list[str], int]]:
    """(imported dynscale module without prefix, names imported from it, line) of a file."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    parts = name.split(".") if name else []
    package = parts if path.name == "__init__.py" else parts[:-1]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                target = ".".join([*base, *([node.module] if node.module else [])])
            elif node.module and node.module.split(".")[0] == "dynscale":
                target = node.module.removeprefix("dynscale").lstrip(".")
            else:
                continue
            found.append((target, [a.name for a in node.names], node.lineno))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "dynscale":
                    found.append((alias.name.removeprefix("dynscale").lstrip("."), [], node.lineno))
    return found


def _arrows(name: str) -> dict[str, int]:
    """The dynscale modules ``name`` imports (``from . import x`` of a module x included) →
    the first line."""
    out: dict[str, int] = {}
    for target, names, line in _imports(name, MODULES[name]):
        hits = [".".join(filter(None, [target, n])) for n in names]
        for dep in [target, *hits]:
            if dep in MODULES and dep != name:
                out.setdefault(dep, line)
    return out


def _layer(module: str) -> int | None:
    """Index in LAYERS of a module: its own name or its top-level package; None: unplaced."""
    top = module.split(".")[0]
    for k, (_, members) in enumerate(LAYERS):
        if module in members or top in members:
            return k
    return None


def _up_arrows(graph: dict[str, dict[str, int]]) -> list[str]:
    """Arrows from a module to one of a higher layer (those in KNOWN_UP excepted)."""
    bad = []
    for name, deps in graph.items():
        for dep, line in deps.items():
            here, there = _layer(name), _layer(dep)
            if here is not None and there is not None and there > here:
                if (name, dep) not in KNOWN_UP:
                    bad.append(f"dynscale.{name} (line {line}) imports dynscale.{dep}")
    return bad


def _circles(graph: dict[str, dict[str, int]]) -> list[frozenset[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out: list[frozenset[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph.get(v, {}):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            part = []
            while True:
                w = stack.pop()
                part.append(w)
                if w == v:
                    break
            if len(part) > 1:
                out.append(frozenset(part))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


GRAPH = {name: _arrows(name) for name in MODULES}


def test_every_module_has_its_place_in_the_layers():
    unplaced = sorted(f"dynscale.{n}" for n in MODULES if _layer(n) is None)
    assert not unplaced, f"modules in no layer of tests/test_layers.py LAYERS: {unplaced}"
    named = [m for _, members in LAYERS for m in members]
    assert len(named) == len(set(named)), "a module is placed in two layers"
    gone = sorted(m for m in named if m not in MODULES)
    assert not gone, f"LAYERS names modules that do not exist: {gone}"


def test_no_module_imports_a_layer_above_its_own():
    bad = _up_arrows(GRAPH)
    assert not bad, "imports from a higher layer:\n" + "\n".join(bad)
    stale = [edge for edge in KNOWN_UP if edge[1] not in GRAPH.get(edge[0], {})]
    assert not stale, f"arrows in KNOWN_UP no longer there (delete them): {stale}"


def test_no_circle_of_imports():
    found = _circles(GRAPH)
    new = [sorted(c) for c in found if c not in KNOWN_CIRCLES]
    assert not new, f"modules that import each other (directly or round a circle): {new}"
    stale = [sorted(c) for c in KNOWN_CIRCLES if c not in found]
    assert not stale, f"circles in KNOWN_CIRCLES no longer there (delete them): {stale}"


def test_the_core_is_the_bottom_of_the_order():
    core = [k for k, (name, _) in enumerate(LAYERS) if name in CORE]
    assert core == list(range(len(core)))  # so no core module imports an outer layer
    assert {"model", "jets", "scaling", "feasible"} <= {n for n in MODULES if _layer(n) in core}


def test_the_checks_catch_what_they_are_for():
    # The checks on small made-up graphs: an arrow up, a circle, a module placed nowhere.
    assert _up_arrows({"model": {"report": 3}}) == [
        "dynscale.model (line 3) imports dynscale.report"
    ]
    assert _up_arrows({"report": {"model": 3}}) == []
    assert _circles({"a": {"b": 1}, "b": {"c": 1}, "c": {"a": 1}, "d": {"a": 1}}) == [
        frozenset("abc")
    ]
    assert _layer("not_placed_anywhere") is None and _layer("io.ros") == _layer("io")


def _public_names(package: str) -> set[str]:
    """The names in a package's ``__all__``, read from its ``__init__.py`` (nothing imported)."""
    tree = ast.parse(MODULES[package].read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets
        ):
            return {ast.literal_eval(e) for e in node.value.elts}  # type: ignore[attr-defined]
    return set()


def _clashes(package: str, names: set[str]) -> list[str]:
    """Modules of ``package`` named like one of its public ``names``."""
    prefix = f"{package}." if package else ""
    inside = {n[len(prefix) :] for n in MODULES if n.startswith(prefix) and n != package}
    return sorted(f"{prefix}{n}" for n in names & {n for n in inside if "." not in n})


def test_no_module_is_named_like_a_public_name_of_its_package():
    # dynscale.verify is the function: a module of that name would hide it when imported
    # (and a namespace would need a __setattr__ workaround); so in every package.
    packages = [n for n, path in MODULES.items() if path.name == "__init__.py"]
    clash = [c for p in packages for c in _clashes(p, _public_names(p))]
    assert not clash, f"modules named like public functions or classes: {clash}"
    assert set(dynscale.__all__) == _public_names("")
    assert _clashes("timing", {"optimize_timing", "compare"}) == ["timing.compare"]


@pytest.mark.parametrize("name", list(MODULES))
def test_no_private_name_crosses_a_module_wall(name):
    bad = [
        f"line {line}: {target}.{n}"
        for target, names, line in _imports(name, MODULES[name])
        for n in names
        if n.startswith("_")
        and not n.startswith("__")
        and target != name
        # importing a private module itself is fine: its public names are the shared API
        and ".".join(filter(None, [target, n])) not in MODULES
    ]
    assert not bad, f"dynscale.{name} imports private names of other modules: {bad}"
