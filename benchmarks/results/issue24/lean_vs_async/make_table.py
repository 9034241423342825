"""The table in curves.md, from the six train logs beside this script.

    python benchmarks/results/issue24/lean_vs_async/make_table.py

Each log is one `epistrap train experiment=robust_single agent.collector=lean|async seed=S` run,
500k frames, then resumed to 1.5M (`resume=.../checkpoint.pt agent.total_frames=1500000`).
"""

from pathlib import Path

import pandas as pd
from scipy import stats

from epistrap.api import md_table

HERE = Path(__file__).parent
#: the windows of mean training return (frames): early, and the continuation to 1.5M
WINDOWS = ((250_000, 500_000), (1_000_000, 1_500_000))
HEAD = ["collector", "seed", "mean training return, 0.25-0.5M frames", "1.0-1.5M frames",
        "kl_lag", "clip_fraction_lag", "frames/s", "update s/batch", "collector s/batch",
        "frames"]  # fmt: skip


def row(f: Path, returns: dict) -> list:
    collector, seed = f.name.split("_")[:2]
    log = pd.read_csv(f)
    means = [log[(log.frames > lo) & (log.frames <= hi)].episode_return_mean.mean()
             for lo, hi in WINDOWS]  # fmt: skip
    for w, m in enumerate(means):
        returns[w][collector].append(m)
    steady = log.iloc[3:]
    has_own = "collector_s" in log and log.collector_s.notna().all()
    own = f"{steady.collector_s.mean():.3f}" if has_own else "n/a"
    return [collector, seed[1:], *(f"{m:,.0f}" for m in means), f"{log.kl_lag.mean():.4f}",
            f"{log.clip_fraction_lag.mean():.3f}", f"{steady.fps.mean():,.0f}",
            f"{steady.update_s.mean():.3f}", own, f"{log.frames.iloc[-1]:,}"]  # fmt: skip


def main() -> None:
    returns = [{"async": [], "lean": []} for _ in WINDOWS]
    rows = [row(f, returns) for f in sorted(HERE.glob("*_train_log.csv"))]
    text = md_table(HEAD, rows) + "\n"
    for (lo, hi), r in zip(WINDOWS, returns, strict=True):
        if any(x != x for v in r.values() for x in v):  # a run not continued that far
            continue
        welch = stats.ttest_ind(r["lean"], r["async"], equal_var=False).pvalue
        mwu = stats.mannwhitneyu(r["lean"], r["async"]).pvalue
        mean = {k: sum(v) / len(v) for k, v in r.items()}
        text += (f"\nMean return over {lo / 1e6:.2f}-{hi / 1e6:.2f}M frames: lean "
                 f"{mean['lean']:,.0f}, async {mean['async']:,.0f}; Welch p = {welch:.2f}, "
                 f"Mann-Whitney p = {mwu:.2f}.\n")  # fmt: skip
    (HERE / "curves.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
