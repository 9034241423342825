"""Same outputs before and after a refactor of the evaluator, on the same seeds and machine.

    git worktree add /tmp/before <commit>
    PYTHONPATH=/tmp/before python benchmarks/outputs_before_after.py write /tmp/out_before
    python benchmarks/outputs_before_after.py write /tmp/out_after
    python benchmarks/outputs_before_after.py compare /tmp/out_before /tmp/out_after

Writes episodes.csv / trace.csv of three runs: the representative evaluate (``+stressor=combined``),
an adaptive evaluate (``checkpoint=adaptive regime=adaptive kappa=dual_ensemble``: DIS, the
online ensemble, λ and α from the checkpoint) and the tiny sweep (4 jobs, in process). ``compare``
checks every CSV byte for byte, else only the columns of :data:`TOLERANCE` may differ, within
it; one line per file; exit 1 on any other difference. Bitwise
equality holds only on one machine and one torch build (float kernels differ across CPUs), which
is why this is a before/after script and not a test against committed files.
"""

from __future__ import annotations

import argparse
import filecmp
import sys
import warnings
from pathlib import Path

warnings.filterwarnings("ignore")

COMMON = ["episodes=3", "trace_episodes=2", "progress=false", "env.max_episode_steps=300"]
RUNS = {
    "representative": ["+stressor=combined"],
    "adaptive": [
        "checkpoint=adaptive",
        "+stressor=combined",
        "regime=adaptive",
        "kappa=dual_ensemble",
    ],
    **{
        f"tiny_{o}_{d}": ["+stressor=combined", f"+observation={o}", f"+dynamics={d}", "seed=0"]
        for o in ("mask1", "mask2")
        for d in ("delay1", "mass1_5")
    },
}


def write(out: Path) -> None:
    from hydra import compose, initialize_config_dir

    from epistrap.api import conf_dir, register_configs
    from epistrap.api import evaluate_config as evaluate

    register_configs()
    for name, overrides in RUNS.items():
        with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
            cfg = compose(config_name="evaluate", overrides=[*overrides, *COMMON])
        evaluate(cfg, out / name)
        print(f"wrote {out / name}")


def _columns_differing(fa: Path, fb: Path) -> dict[str, float]:
    """Column -> max relative difference, for the columns that are not byte-identical."""
    import numpy as np
    import pandas as pd

    x, y = pd.read_csv(fa), pd.read_csv(fb)
    if list(x.columns) != list(y.columns) or len(x) != len(y):
        return {"<shape or columns>": float("inf")}
    out = {}
    for c in x.columns:
        if x[c].astype(str).equals(y[c].astype(str)):
            continue
        if x[c].dtype.kind not in "fi" or y[c].dtype.kind not in "fi":
            out[c] = float("inf")
            continue
        u, v = x[c].to_numpy(float), y[c].to_numpy(float)
        rel = np.abs(u - v) / np.maximum(np.abs(v), 1e-300)
        out[c] = float(np.nanmax(np.where(np.isnan(u) & np.isnan(v), 0.0, rel)))
    return out


#: columns allowed to differ, and by how much (relative): the epistemic-gap probe now solves its
#: ridge fits in float64 (it solved in the actor state's float32 before, ~1e-4 relative error on
#: these runs; the float64 solve agrees with a float64 per-fold fit to 1e-14)
TOLERANCE = {
    "epistemic_gap_0_50": 1e-3,
    "epistemic_gap_50_200": 1e-3,
    "epistemic_gap_200_end": 1e-3,
}


def compare(a: Path, b: Path) -> int:
    """Byte-identical, or only :data:`TOLERANCE` columns differ, within their tolerance."""
    bad = 0
    for name in RUNS:
        for f in ("episodes.csv", "trace.csv"):
            if filecmp.cmp(a / name / f, b / name / f, shallow=False):
                print(f"same  {name}/{f}")
                continue
            cols = _columns_differing(a / name / f, b / name / f)
            ok = all(r <= TOLERANCE.get(c, 0.0) for c, r in cols.items())
            bad += not ok
            verdict = "within tolerance" if ok else "DIFFERENT"
            detail = ", ".join(f"{c} {r:.1e}" for c, r in cols.items())
            print(f"{verdict}  {name}/{f}: {detail}")
    return 1 if bad else 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("mode", choices=["write", "compare"])
    ap.add_argument("dirs", nargs="+", type=Path)
    args = ap.parse_args(argv)
    if args.mode == "write":
        write(args.dirs[0])
        return 0
    return compare(*args.dirs[:2])


if __name__ == "__main__":
    sys.exit(main())
