"""How many of each agent's "meaningful" super-additive configurations survive a stricter reading.

The paper's class (S > 5 % of R_C1) is a point estimate per configuration; with 120
configurations of 8 paired episodes some pass by chance. Per agent this counts: meaningful;
meaningful with the bootstrap CI of S above 0; meaningful and rejected by Benjamini-Hochberg at
5 % over the agent's 120 ANOVA p-values, and over its sign-flip p-values (with 8 pairs the
smallest sign-flip p is 1/128, so none can pass BH over 120 tests); and, among configurations
where each single half costs <= 30 %, how many are meaningful; grid means of L2, L3, L4 and the
additive prediction.

    python benchmarks/agents_multiplicity.py benchmarks/results/agents_sweep/interaction_effects.csv
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd
from statsmodels.stats.multitest import multipletests

from epistrap.api import md_table


def table(effects: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for agent, g in effects.groupby("agent", sort=False):
        m = (g["class"] == "meaningful").to_numpy()
        small = ((g.loss_frac_C2 <= 0.3) & (g.loss_frac_C3 <= 0.3)).to_numpy()
        rows.append(
            {
                "agent": agent,
                "configs": len(g),
                "meaningful": int(m.sum()),
                "meaningful, CI > 0": int((m & (g.ci_low > 0).to_numpy()).sum()),
                "meaningful, BH ANOVA": int(
                    (m & multipletests(g.p_value_anova, 0.05, "fdr_bh")[0]).sum()
                ),
                "meaningful, BH sign-flip": int(
                    (m & multipletests(g.p_value, 0.05, "fdr_bh")[0]).sum()
                ),
                "single halves <= 30 %": int(small.sum()),
                "of those meaningful": int((small & m).sum()),
                "mean L2": g.loss_frac_C2.mean(),
                "mean L3": g.loss_frac_C3.mean(),
                "mean L4": g.loss_frac_C4.mean(),
                "mean additive": g.additive_frac.mean(),
            }
        )
    return pd.DataFrame(rows)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1 or not Path(argv[0]).is_file():
        print(
            f"usage: agents_multiplicity.py INTERACTION_EFFECTS_CSV (got {argv})", file=sys.stderr
        )
        return 2
    t = table(pd.read_csv(argv[0]))
    out = Path(argv[0]).with_name("multiplicity.md")
    fmt = {c: "{:.0%}".format for c in t.columns if c.startswith("mean ")}
    cells = t.assign(**{c: t[c].map(f) for c, f in fmt.items()}).astype(str)
    rows = [list(r) for r in cells.itertuples(index=False)]
    out.write_text(md_table(list(cells.columns), rows) + "\n")
    print(t.to_string(index=False, formatters=fmt))
    print(f"-> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
