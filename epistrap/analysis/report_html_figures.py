"""Figures that ``report.html`` draws from the analysis CSVs (no PNG of them exists)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from epistrap.analysis.plots import _figure, _png


def identification_bars(ident: pd.DataFrame) -> bytes:
    """Per agent and true dynamics kind: the share of episodes whose belief names the kind 50
    steps after onset and the share identified by the episode's end, C3 beside C4
    (identification.csv) — the epistemic trap as attribution that the mask delays or breaks."""
    agents = list(dict.fromkeys(ident["agent"]))
    fig = _figure(max(6.0, 3.2 * len(agents)), 3.4)
    axes = np.atleast_1d(fig.subplots(1, len(agents), squeeze=False)[0])
    for ax, agent in zip(axes, agents, strict=False):
        d = ident[ident["agent"] == agent]
        kinds = sorted(set(d["true_kind"]))
        x = np.arange(len(kinds))
        for j, (cond, hatch) in enumerate((("C3", ""), ("C4", "//"))):
            g = d[d["condition"] == cond].set_index("true_kind").reindex(kinds)
            ax.bar(x + (j - 0.5) * 0.38, 100 * g["attribution_at_50"], 0.36, hatch=hatch,
                   color="#4c72b0", alpha=0.55, label=f"{cond}: right at +50")  # fmt: skip
            ax.plot(x + (j - 0.5) * 0.38, 100 * g["identified"], "k^" if j else "ko",
                    label=f"{cond}: identified by the end")  # fmt: skip
        ax.set_xticks(x, kinds, rotation=25, fontsize=8)
        ax.set_ylim(0, 105)
        ax.set_title(agent, fontsize=9)
        ax.set_ylabel("% of episodes")
    axes[-1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.suptitle("Identification of θ after onset: C3 (dynamics alone) vs C4 (with the mask)",
                 fontsize=10)  # fmt: skip
    return _png(fig)
