"""Does the probe measure (epistrap/evaluation/probe.py) see run-time DIS? The shipped nominal
agent on the representative case with and without DIS (``regime=adaptive``, limp scale 1 so the
chosen action is executed as chosen), paired episodes, C1 and C4:

    python benchmarks/suites/probe_check.py --episodes 4 --steps 300 \
        --out benchmarks/results/suites/probe
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

import epistrap.api as ea
from epistrap.api import md_table, probe_did

RUNS = {
    "ensemble": {
        "passive": ["regime=passive"],
        "DIS (regime=adaptive)": ["regime=adaptive", "regime.limp_scale=1.0"],
    },
    # the probe reads the information about θ under the belief; DIS on θ beside the passive run
    "theta": {
        "passive": ["regime=passive", "belief=walker2d", "probe_source=theta"],
        "DIS on θ (regime=adaptive_theta)": [
            "regime=adaptive_theta",
            "belief=walker2d",
            "probe_source=theta",
        ],
    },
}
COLS = ["probe_rank_pre", "probe_rank_post", "probe_info_gain_pre", "probe_info_gain_post",
        "dis_frac", "return"]  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=4)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--source", choices=sorted(RUNS), default="ensemble",
                    help="the probe's instrument (probe_source)")  # fmt: skip
    a = ap.parse_args()
    rows = []
    for name, over in RUNS[a.source].items():
        over = [*over, f"env.max_episode_steps={a.steps}", "conditions=[C1,C4]"]
        out = a.out / name.split()[0]
        res = ea.evaluate("nominal", stressor="combined", episodes=a.episodes,
                          kappa="dual_ensemble", overrides=over, out_dir=out)  # fmt: skip
        eps = res.episodes
        for cond, g in eps.groupby("condition"):
            rows.append({"run": name, "condition": cond, **g[COLS].mean().to_dict()})
        did = probe_did(eps)
        rows.append({"run": name, "condition": "DiD C4 − C1", "probe_rank_post": did.mean()})
    table = pd.DataFrame(rows)
    fmt = lambda v: "" if pd.isna(v) else (f"{v:.3f}" if abs(v) < 100 else f"{v:.0f}")  # noqa: E731
    text = md_table(list(table.columns), [[r[0], r[1], *map(fmt, r[2:])] for r in
                                          table.itertuples(index=False)])  # fmt: skip
    a.out.mkdir(parents=True, exist_ok=True)
    cmd = f"python benchmarks/suites/probe_check.py --source {a.source}"
    (a.out / "table.md").write_text(
        f"```bash\n{cmd} --episodes {a.episodes} --steps {a.steps} --out {a.out}\n```\n\n{text}\n"
    )
    table.to_csv(a.out / "table.csv", index=False)
    print(text)


if __name__ == "__main__":
    main()
