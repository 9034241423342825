"""One C4 episode of a run with the belief beside the agent: the belief per dynamics kind over
time, where DIS acted, and the forward velocity (issue #21's figure).

    python benchmarks/belief_agent/episode_figure.py JOB_DIR --out FIG.png [--episode 0]

JOB_DIR: an `epistrap evaluate` run dir (or a multirun job dir) evaluated with belief=walker2d;
its trace.csv must hold the traced C4 episode.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("job", type=Path)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--episode", type=int, default=0)
    a = ap.parse_args()
    tr = pd.read_csv(a.job / "trace.csv")
    s = json.loads((a.job / "summary.json").read_text())
    ep = tr[(tr.condition == "C4") & (tr.episode == a.episode)].sort_values("t")
    kinds = [
        c for c in ep.columns if c.startswith("belief_p_") and not c.startswith("belief_p_obs")
    ]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for c in kinds:
        ax1.plot(ep.t, ep[c], label=c.removeprefix("belief_p_"))
    ax1.axvline(s["onset"], color="k", ls=":", lw=1)
    dis = ep[ep.dis.astype(bool)]
    ax1.scatter(dis.t, [1.04] * len(dis), marker="|", color="tab:red", label="DIS acts")
    ax1.set_ylabel("belief P(kind)")
    ax1.set_ylim(-0.02, 1.1)
    ax1.legend(fontsize=7, ncol=3, loc="center right")
    ax1.set_title(f"{s['agent']}: {s['configuration_id']}, C4 episode {a.episode}", loc="left")
    ax2.plot(ep.t, ep.vx, color="tab:green")
    ax2.axvline(s["onset"], color="k", ls=":", lw=1)
    ax2.set_ylabel("V_x (m/s)")
    ax2.set_xlabel("step t")
    fig.tight_layout()
    a.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(a.out, dpi=110)
    print(a.out)


if __name__ == "__main__":
    main()
