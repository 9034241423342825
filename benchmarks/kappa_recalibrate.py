"""τ_low for a κ variant at the issue's false-alarm bar, calibrated on some seeds and tested on
the others (#20): the paper's App. B rule puts τ_low just above the 95th percentile of C1 κ, so
about 5 % of nominal steps sit above it by construction; the bar is ≤ 1 %. Per variant of a
`benchmarks/kappa_grids.py` run: τ_low* = the q-quantile of post-onset C1 κ over the
calibration seeds, rounded up to the 0.05 grid (App. B's); then, on the test seeds only, the
share of post-onset C1 steps above τ_low*, and per costly (> 20 % loss) single dynamics half
the median detection delay (5 steps in a row above τ_low*; never = ∞) and AUROC vs C1
(threshold-free, as kappa_validity.csv).

    python benchmarks/kappa_recalibrate.py --runs /work/runs/kappa_grids_belief \
        --variants paper,belief,belief_theta,measured \
        --out benchmarks/results/kappa_grids_belief/recalibrated.md
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import pandas as pd

from epistrap.api import auroc, collect_sweep, detection_delay, md_table


def _post(trace: pd.DataFrame, meta: pd.DataFrame) -> pd.DataFrame:
    tr = trace
    if "onset" not in tr:
        tr = tr.join(meta.set_index("configuration_id")["onset"], on="configuration_id")
    return tr[tr["t"] >= tr["onset"]]


def recalibrate(sweep_dir: Path, q: float, calib_seeds, grid_step: float = 0.05) -> dict:
    sw = collect_sweep(sweep_dir, progress=False)
    first = sw.episodes.groupby("configuration_id").first()
    seeds, dyn = first["seed"], first["dynamics_stressor"]
    eff = sw.episodes.groupby(["configuration_id", "condition"])["return"].mean().unstack()
    loss3 = 1 - eff["C3"] / eff["C1"]
    tr = sw.trace.join(seeds.rename("seed"), on="configuration_id")
    post = _post(tr, sw.meta)
    calib = post["seed"].isin(calib_seeds)
    c1 = post["condition"] == "C1"
    tau = math.ceil(np.quantile(post.loc[calib & c1, "kappa"], q) / grid_step) * grid_step
    test_c1 = post.loc[~calib & c1, "kappa"]
    onsets = sw.meta.set_index("configuration_id")["onset"]
    rows = {}
    for cid, g in tr[~tr["seed"].isin(calib_seeds)].groupby("configuration_id"):
        if not loss3.get(cid, 0) > 0.2:
            continue
        onset = float(onsets[cid])
        c3 = g[g["condition"] == "C3"]
        delays = [detection_delay(e["kappa"], e["t"], onset, tau) for _, e in c3.groupby("episode")]
        c1k = g[(g["condition"] == "C1") & (g["t"] >= onset)]["kappa"]
        rows.setdefault(dyn[cid], []).append(
            (
                auroc(c3.loc[c3["t"] >= onset, "kappa"], c1k),
                np.nan_to_num(np.median(delays), nan=np.inf),
            )
        )
    per = {k: (np.median([a for a, _ in v]), np.median([d for _, d in v])) for k, v in rows.items()}
    return {"tau_low": tau, "c1_above": float((test_c1 > tau).mean()), "per": per}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=Path, required=True)
    ap.add_argument("--variants", default="paper,belief,belief_theta,measured")
    ap.add_argument("--grids", default="paper,mild")
    ap.add_argument("--q", type=float, default=0.99)
    ap.add_argument("--calib-seeds", default="0,1")
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args()
    calib = [int(s) for s in a.calib_seeds.split(",")]
    header = ["grid", "variant", "τ_low*", "C1 > τ_low* (test seeds)", "min AUROC",
              "max median delay", "per costly C3 stressor: AUROC / delay"]  # fmt: skip
    table = []
    for grid in a.grids.split(","):
        for v in a.variants.split(","):
            d = a.runs / grid / v
            if not d.is_dir():
                continue
            r = recalibrate(d, a.q, calib)
            per = r["per"]
            worst = max((y for _, y in per.values()), default=np.nan)
            table.append([grid, v, f"{r['tau_low']:.2f}", f"{100 * r['c1_above']:.1f} %",
                          f"{min(x for x, _ in per.values()):.2f}" if per else "—",
                          f"{worst:.0f}".replace("inf", "never"),
                          "; ".join(f"{k} {x:.2f}/{y:.0f}".replace("/inf", "/never")
                                    for k, (x, y) in sorted(per.items()))])  # fmt: skip
    cmd = (f"python benchmarks/kappa_recalibrate.py --runs {a.runs} --variants {a.variants} "
           f"--grids {a.grids} --q {a.q} --calib-seeds {a.calib_seeds} --out {a.out}")  # fmt: skip
    text = (f"```bash\n{cmd}\n```\n\nτ_low* = the {a.q:g} quantile of post-onset C1 κ on seeds "
            f"{a.calib_seeds} (rounded up to 0.05); the other columns on the other seeds.\n\n"
            + md_table(header, table) + "\n")  # fmt: skip
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
