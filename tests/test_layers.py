"""The library's walls (README, "How it is built"), read from the source: every import
statement of every module under cpgjax/, at module level or inside a function. Nothing is
imported or compiled here (tests/test_export.py and test_export_servos.py run the
exporter and look at sys.modules)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "cpgjax"


def _name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, ast.Module]:
    return {_name(p): ast.parse(p.read_text(), str(p)) for p in sorted(PACKAGE.rglob("*.py"))}


MODULES = _modules()


def _imports(tree: ast.Module, where: str, top_only: bool) -> set[str]:
    """Modules an import statement names: ``from a import b`` names ``a`` and, where
    ``a.b`` is a module of the package, ``a.b``; each also runs its parent packages."""
    nodes = tree.body if top_only else ast.walk(tree)
    out = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            out |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            assert not node.level, f"{where}: relative import (the package imports by absolute names)"
            base = node.module
            out.add(base)
            out |= {f"{base}.{alias.name}" for alias in node.names if f"{base}.{alias.name}" in MODULES}
        elif top_only and isinstance(node, ast.If | ast.Try | ast.With):
            # module-level blocks run at import (TYPE_CHECKING blocks do not)
            if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
                continue
            out |= _imports(ast.Module(body=[*ast.iter_child_nodes(node)], type_ignores=[]), where, True)
    parents = {".".join(m.split(".")[:k]) for m in out for k in range(1, m.count(".") + 1)}
    return out | parents


AT_IMPORT = {m: _imports(t, m, True) for m, t in MODULES.items()}
ANYWHERE = {m: _imports(t, m, False) for m, t in MODULES.items()}


def _closure(start: str, deep: bool) -> set[str]:
    """What importing ``start`` and calling its functions may import: its own imports
    (any level), then what importing each of those runs: their module-level imports
    only, or with ``deep`` their function-level ones too (whatever anything it reaches
    could call)."""
    edges = ANYWHERE if deep else AT_IMPORT
    seen, todo = set(), list(ANYWHERE[start])
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        todo += edges.get(m, ())
    return seen


def _reaches(start: str, forbidden: str, deep: bool = False) -> list[str]:
    return sorted(m for m in _closure(start, deep) if m == forbidden or m.startswith(forbidden + "."))


CPG_MATHS = ["cpgjax.params", "cpgjax.integrate", "cpgjax.network", "cpgjax.drive", "cpgjax.feedback",
             "cpgjax.gaits", "cpgjax.networks", "cpgjax.modelfile"] + sorted(m for m in MODULES if m.startswith("cpgjax.oscillators"))


def test_the_modules_are_found():
    assert {"cpgjax.sim", "cpgjax.sim.plant", "cpgjax.robots.registry", "cpgjax.export.exporter"} <= set(MODULES)
    assert "cpgjax.robots" in AT_IMPORT["cpgjax.sim.plant"] and "cpgjax.sim.plant" in AT_IMPORT["cpgjax.sim.scan"]


@pytest.mark.parametrize("module", CPG_MATHS)
def test_the_cpg_maths_never_imports_mujoco(module):
    assert module in MODULES
    assert _reaches(module, "mujoco", deep=True) == [] and _reaches(module, "cpgjax.robots", deep=True) == []


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m.startswith("cpgjax.export")))
def test_the_exporter_never_imports_mjx_or_the_simulator(module):
    # Not deep: the exporter calls the registry, whose salamander module runs the
    # simulator in one function (rollouts) the exporter never calls.
    assert _reaches(module, "mujoco.mjx") == [] and _reaches(module, "cpgjax.sim") == []


def test_only_the_cli_imports_the_cli():
    users = sorted(m for m, names in ANYWHERE.items()
                   if not (m.startswith("cpgjax.cli") or m == "cpgjax.__main__") and any(n.startswith("cpgjax.cli") for n in names))
    assert users == []


def test_nothing_below_the_cli_prints_or_exits():
    calls = []
    for m, tree in MODULES.items():
        if m.startswith("cpgjax.cli") or m == "cpgjax.__main__":
            continue
        for node in ast.walk(tree):
            f = getattr(node, "func", None)
            name = f.id if isinstance(f, ast.Name) else f"{ast.unparse(f.value)}.{f.attr}" if isinstance(f, ast.Attribute) else ""
            if name in ("print", "exit", "quit", "sys.exit", "os._exit"):
                calls.append(f"{m}:{node.lineno} {name}")
    assert calls == []


# Floors: each module may import only what lies below it.
FLOORS = {
    "cpgjax.sim.plant": ["cpgjax.sim.scan", "cpgjax.sim.protocol"],
    "cpgjax.sim.scan": ["cpgjax.sim.protocol"],
    "cpgjax.media": ["cpgjax.sim", "cpgjax.robots"],
    "cpgjax.objectives": ["cpgjax.sim", "mujoco"],
    "cpgjax.robots.registry": ["cpgjax.sim", "cpgjax.robots.hexapod3", "cpgjax.robots.salamander", "cpgjax.robots.fish3"],
}


@pytest.mark.parametrize("module", sorted(FLOORS))
def test_no_import_runs_back_up_a_floor(module):
    above = FLOORS[module]
    assert [n for n in sorted(ANYWHERE[module]) if any(n == a or n.startswith(a + ".") for a in above)] == []


@pytest.mark.parametrize("robot", ["hexapod3", "salamander", "fish3"])
def test_a_robot_module_builds_on_the_registry_alone(robot):
    # At import: the registry's classes and CPG data; the simulator only inside functions
    # (salamander.rollouts), so importing the registry never imports MJX.
    at_import = AT_IMPORT[f"cpgjax.robots.{robot}"]
    assert "cpgjax.robots.registry" in at_import
    assert [n for n in sorted(at_import) if n.startswith(("cpgjax.sim", "mujoco"))] == []
