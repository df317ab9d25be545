"""The import layers: the core never imports the outer layers, and no private name crosses a
module wall.

The core is the flat pipeline (model → trajectory → jets → polynomials → limits → feasible sets →
results → verify); the outer layers are the packages ``timing``, ``plots``, ``io``, ``sweep`` and
the modules ``report`` and ``cli``. Alias modules kept for old import paths (``optimize``,
``compare``, ``plotting``, ``jobfile``) belong to the outer layer they re-export.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import dynscale

PACKAGE = Path(dynscale.__file__).resolve().parent
OUTER = {"timing", "plots", "io", "sweep", "report", "cli", "optimize", "compare", "plotting"}
OUTER |= {"jobfile", "__main__"}


def _modules() -> dict[str, Path]:
    """Dotted names below dynscale (without the prefix) → file."""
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
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1] if node.level > 1 else package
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


def _layer(module: str) -> str:
    return "outer" if module and module.split(".")[0] in OUTER else "core"


@pytest.mark.parametrize("name", [n for n in MODULES if n and _layer(n) == "core"])
def test_core_never_imports_the_outer_layers(name):
    bad = [
        f"line {line}: {target}"
        for target, _, line in _imports(name, MODULES[name])
        if target and _layer(target) == "outer"
    ]
    assert not bad, f"dynscale.{name} imports an outer layer: {bad}"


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


def test_the_layers_cover_every_module():
    assert {"model", "jets", "scaling", "feasible"} <= {n for n in MODULES if _layer(n) == "core"}
    assert "cli" in MODULES
