"""The table in curves.md, from the six train logs beside this script.

python benchmarks/results/issue24/lean_vs_async/make_table.py
"""

from pathlib import Path

import pandas as pd
from scipy import stats

from epistrap.analysis.report import md_table

HERE = Path(__file__).parent
rows, ret = [], {"async": [], "lean": []}
for f in sorted(HERE.glob("*_train_log.csv")):
    collector, seed = f.name.split("_")[:2]
    log = pd.read_csv(f)
    window = log[(log.frames > 250_000) & (log.frames <= 500_000)]
    steady = log.iloc[3:]
    ret[collector].append(window.episode_return_mean.mean())
    has_own = "collector_s" in log and log.collector_s.notna().all()
    own = f"{steady.collector_s.mean():.3f}" if has_own else "n/a"
    rows.append([collector, seed[1:], f"{ret[collector][-1]:,.0f}", f"{log.kl_lag.mean():.4f}",
                 f"{log.clip_fraction_lag.mean():.3f}", f"{steady.fps.mean():,.0f}",
                 f"{steady.update_s.mean():.3f}", own, f"{log.wall_s.iloc[-1]:.0f}"])  # fmt: skip
welch = stats.ttest_ind(ret["lean"], ret["async"], equal_var=False).pvalue
mwu = stats.mannwhitneyu(ret["lean"], ret["async"]).pvalue
head = [
    "collector",
    "seed",
    "mean training return, 0.25-0.5M frames",
    "kl_lag",
    "clip_fraction_lag",
    "frames/s",
    "update s/batch",
    "collector s/batch",
    "wall s",
]
mean = {k: sum(v) / len(v) for k, v in ret.items()}
text = (
    md_table(head, rows)
    + f"\n\nMean return: lean {mean['lean']:,.0f}, async {mean['async']:,.0f}; "
    + f"Welch p = {welch:.2f}, Mann-Whitney p = {mwu:.2f}.\n"
)
(HERE / "curves.md").write_text(text)
print(text)
