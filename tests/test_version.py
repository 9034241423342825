"""One version: ``epistrap.__version__`` (a literal in epistrap/__init__.py) is what
pyproject.toml builds the distribution with, and what ``epistrap --version`` prints."""

from __future__ import annotations

import ast
import importlib.metadata
import subprocess
import sys
from pathlib import Path

import pytest

import epistrap
from epistrap.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_version_is_the_installed_distributions():
    installed = importlib.metadata.version("epistrap")
    assert epistrap.__version__ == installed, (
        f"epistrap.__version__ {epistrap.__version__} != installed metadata {installed}: "
        'reinstall (pip install -e ".[dev]")'
    )


def test_pyproject_reads_the_version_from_the_package():
    tomllib = pytest.importorskip("tomllib")
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" not in meta["project"] and "version" in meta["project"]["dynamic"]
    assert meta["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "epistrap.__version__"}


def test_version_is_a_literal_setuptools_reads_without_importing():
    tree = ast.parse((ROOT / "epistrap" / "__init__.py").read_text())
    values = [
        node.value
        for node in tree.body
        if isinstance(node, ast.Assign) and [t.id for t in node.targets] == ["__version__"]
    ]
    assert len(values) == 1 and isinstance(values[0], ast.Constant)
    assert values[0].value == epistrap.__version__


@pytest.mark.parametrize("flag", ["--version", "-V"])
def test_cli_prints_the_version(flag, capsys):
    main([flag])
    assert capsys.readouterr().out == f"epistrap {epistrap.__version__}\n"


def test_console_script_prints_the_version():
    (ep,) = importlib.metadata.distribution("epistrap").entry_points.select(
        group="console_scripts", name="epistrap"
    )
    assert ep.load() is main
    script = Path(sys.executable).parent / "epistrap"
    cmd = [str(script)] if script.is_file() else [sys.executable, "-m", "epistrap.cli"]
    out = subprocess.run([*cmd, "--version"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout == f"epistrap {epistrap.__version__}\n"
