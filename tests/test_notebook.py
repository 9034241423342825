"""notebooks/analysis.ipynb runs top to bottom on a fresh `epistrap analyze` output."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from analysis_fixtures import build_sweep

from epistrap.analysis import run_analyze

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK = ROOT / "notebooks" / "analysis.ipynb"


def _kernelspec(tmp_path: Path) -> str:
    """A kernelspec whose argv is *this* interpreter (the venv's), found via JUPYTER_PATH."""
    name = "epistrap-test"
    spec = tmp_path / "jupyter" / "kernels" / name
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(
        json.dumps(
            {
                "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
                "display_name": "epistrap test",
                "language": "python",
            }
        )
    )
    return name


def test_analysis_notebook_executes(tmp_path, monkeypatch):
    out = run_analyze(build_sweep(tmp_path / "sweep"), n_boot=200)
    kernel = _kernelspec(tmp_path)
    monkeypatch.setenv("JUPYTER_PATH", str(tmp_path / "jupyter"))
    monkeypatch.setenv("JUPYTER_RUNTIME_DIR", str(tmp_path / "runtime"))
    monkeypatch.setenv("IPYTHONDIR", str(tmp_path / "ipython"))
    monkeypatch.setenv("EPISTRAP_ANALYSIS_DIR", str(out))
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(
        nb, kernel_name=kernel, timeout=120, resources={"metadata": {"path": str(NOTEBOOK.parent)}}
    )
    client.execute()  # raises CellExecutionError on any failing cell

    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    pngs = [o for o in outputs if "image/png" in o.get("data", {})]
    from epistrap.analysis import figure_paths

    # figure2_replica, synergy_heatmap, kappa_by_condition, loss_bars, kappa_vs_loss, leaderboard
    # (one agent)
    assert len(pngs) == len(figure_paths(out)) == 6
    text = "\n".join(
        str(o.get("data", {}).get("text/markdown", ""))
        + str(o.get("data", {}).get("text/plain", ""))
        + str(o.get("text", ""))
        for o in outputs
    )
    assert "Super-additivity (paper Sec. 1.2)" in text  # summary.md rendered
    assert "A0" in text and "meaningful" in text  # interaction effects table
    assert "0.036" in text  # κ table with the paper's means
    assert "MuJoCo diverged" in text  # failed jobs listed
    assert str(out.resolve()) in text
