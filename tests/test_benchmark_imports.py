"""The benchmarks reach the library through one surface, ``epistrap.api`` (issue #39).

A benchmark that imports ``epistrap.policy.load`` or a private ``_name`` breaks whenever the
library moves a function; one that edits ``sys.path`` runs code the installed package does not
have. The check parses every benchmark script and names each offending line.
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import epistrap.api as api

ROOT = Path(__file__).resolve().parents[1]

# what a script may take from the top-level package: registering the gym ids is its import
TOP_LEVEL_OK = {"__version__", "__file__", "evaluate_agent", "analyze_sweep"}


def _api_names() -> set[str]:
    public = {n for n in vars(api) if not n.startswith("_")}
    return public | set(api.SCRIPTING)


def _import_from(node: ast.ImportFrom, allowed: set[str]) -> list[str]:
    if node.module == "epistrap.api":
        return [a.name for a in node.names if a.name not in allowed]
    if node.module == "epistrap":
        return [a.name for a in node.names if a.name not in TOP_LEVEL_OK | {"api"}]
    return [f"{node.module} (use epistrap.api)"]


def _edits_sys_path(node: ast.Attribute) -> bool:
    """``sys.path.insert`` / ``sys.path.append`` / ``sys.path.extend`` …"""
    inner = node.value
    return (
        isinstance(inner, ast.Attribute)
        and isinstance(inner.value, ast.Name)
        and (inner.value.id, inner.attr) == ("sys", "path")
    )


def _alias_use(node: ast.Attribute, aliases: dict[str, str], allowed: set[str]) -> str | None:
    """An attribute read through ``import epistrap[.api] as x`` that the surface lacks."""
    if not isinstance(node.value, ast.Name) or node.value.id not in aliases:
        return None
    module = aliases[node.value.id]
    ok = allowed if module == "epistrap.api" else TOP_LEVEL_OK | {"api"}
    return None if node.attr in ok else f"uses {module}.{node.attr}"


def surface_problems(source: str, name: str = "<script>") -> list[str]:
    """One line per import that goes around ``epistrap.api`` or per ``sys.path`` edit."""
    allowed = _api_names()
    found: list[tuple[int, str]] = []
    aliases: dict[str, str] = {}  # local name -> "epistrap" | "epistrap.api"
    tree = ast.parse(source, filename=name)
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("epistrap"):
            found += [(node.lineno, f"imports {b}") for b in _import_from(node, allowed)]
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name in ("epistrap", "epistrap.api"):
                    aliases[a.asname or a.name] = a.name
                elif a.name.startswith("epistrap."):
                    found.append((node.lineno, f"imports {a.name} (use epistrap.api)"))
        elif isinstance(node, ast.Attribute) and _edits_sys_path(node):
            found.append((node.lineno, "edits sys.path"))
    for node in ast.walk(tree):
        use = _alias_use(node, aliases, allowed) if isinstance(node, ast.Attribute) else None
        if use:
            found.append((node.lineno, use))
    return [f"{name}:{line}: {what}" for line, what in sorted(found)]


def test_every_benchmark_imports_the_library_only_through_epistrap_api():
    scripts = sorted((ROOT / "benchmarks").rglob("*.py"))
    assert len(scripts) > 20
    problems = [
        p for s in scripts for p in surface_problems(s.read_text(), str(s.relative_to(ROOT)))
    ]
    assert problems == []


def test_the_check_names_each_way_around_the_surface():
    planted = (
        "import sys\n"
        "sys.path.insert(0, '.')\n"
        "from epistrap.policy.load import load_policy\n"
        "from epistrap.api import _python_argv, load_policy as lp\n"
        "import epistrap.api as ea\n"
        "ea.not_a_name\n"
        "import epistrap.rl.trainer\n"
        "from epistrap.api import compose_config\n"  # allowed
    )
    problems = surface_problems(planted)
    assert [p.split(": ", 1)[1] for p in problems] == [
        "edits sys.path",
        "imports epistrap.policy.load (use epistrap.api)",
        "imports _python_argv",
        "uses epistrap.api.not_a_name",
        "imports epistrap.rl.trainer (use epistrap.api)",
    ], problems


def test_every_scripting_name_resolves_to_what_it_names():
    for name, (module, attr) in api.SCRIPTING.items():
        target = importlib.import_module(module)
        expected = getattr(target, attr) if attr else target
        assert getattr(api, name) is expected, name
    assert set(api.SCRIPTING) <= set(dir(api))
