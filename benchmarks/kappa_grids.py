"""κ validity of every σ_θ variant on the paper's and the mild grid (#11), shipped nominal agent.

    python benchmarks/kappa_grids.py --out benchmarks/results/kappa_grids
    python benchmarks/kappa_grids.py --variants paper,nll+robust --episodes 4 --out /tmp/kg
    python benchmarks/kappa_grids.py --variants paper,belief,belief_theta,measured \
        --out benchmarks/results/kappa_grids_belief          # the κ that reads the belief (#20)

For each variant (``SIGMA[+STANDARDISE][@NOISE_FLOOR]``, as in ``kappa_variants.py``) and grid, one
``epistrap multirun`` with ``agent_label=<variant>`` under ``OUT/<grid>/<variant>``, then one
``epistrap analyze OUT/<grid>`` that reports the variants side by side (they are "agents" to
it: never merged). Finally ``OUT/summary.md``: per variant and grid, the issue's bar — C1 steps
above τ_low, AUROC and median detection delay of every single dynamics stressor that costs the
agent > 20 % (C3 rows; a configuration that never detected counts as an infinite delay), and
the largest share of post-onset steps in High among halves (C2/C3) that cost < 5 %.
Jobs already complete are skipped by ``epistrap multirun`` (rerun the same command to resume).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from epistrap.api import md_table

GRIDS = {"paper": [], "mild": ["sweep=mild"]}


#: κ variants that read the shipped belief (#20; docs/belief.md): σ_θ = 1 − P(nominal) and/or σ_s
#: from the belief's sensor and delay heads instead of the stressor description
BELIEF_VARIANTS = {
    "belief": ["kappa.sigma_theta_source=belief", "kappa.sigma_s=measured"],
    "belief_theta": ["kappa.sigma_theta_source=belief"],
    "measured": ["kappa.sigma_s=measured"],
}


def overrides(variant: str) -> list:
    if variant in BELIEF_VARIANTS:
        return ["belief=walker2d", *BELIEF_VARIANTS[variant]]
    rest, _, floor = variant.partition("@")
    sigma, _, std = rest.partition("+")
    out = [f"kappa.sigma_theta={sigma}"]
    out += [f"kappa.standardise={std}"] if std else []
    out += [f"kappa.noise_floor={floor}"] if floor else []
    return out


def label(variant: str) -> str:
    return "k_" + variant.replace("+", "_").replace("@", "_at_")


def summarise(analysis: Path, grid: str) -> list:
    v = pd.read_csv(analysis / "kappa_validity.csv")
    eff = pd.read_csv(analysis / "interaction_effects.csv")
    loss = eff.set_index(["agent", "configuration_id"])[
        ["loss_frac_C2", "loss_frac_C3", "dynamics_stressor"]
    ]
    v = v.join(loss, on=["agent", "configuration_id"])
    kbc = pd.read_csv(analysis / "kappa_by_configuration.csv")
    loss_of = {
        (r.agent, r.configuration_id, c): getattr(r, f"loss_frac_{c}")
        for r in eff.itertuples()
        for c in ("C2", "C3")
    }
    rows = []
    for agent, g in v.groupby("agent"):
        c3 = g[g.condition == "C3"]
        costly = c3[c3.loss_frac_C3 > 0.2]
        # a configuration whose traced episode never detected the change counts as an infinite delay
        costly = costly.assign(delay_or_inf=costly.median_delay.fillna(np.inf))
        by_stressor = costly.groupby("dynamics_stressor").agg(
            auroc=("auroc", "median"), delay=("delay_or_inf", "median")
        )
        c1 = g.drop_duplicates("configuration_id")
        occ = kbc[(kbc.agent == agent) & kbc.condition.isin(["C2", "C3"])]
        harmless = occ[
            occ.apply(
                lambda r, agent=agent: (
                    loss_of.get((agent, r.configuration_id, r.condition), np.nan) < 0.05
                ),
                axis=1,
            )
        ]
        rows.append(
            dict(
                grid=grid,
                variant=agent.removeprefix("k_"),
                c1_above_low=float(c1.c1_frac_above_low.mean()),
                c1_above_high=float(c1.c1_frac_above_high.mean()),
                costly_min_auroc=float(by_stressor.auroc.min()) if len(by_stressor) else np.nan,
                # a stressor never detected counts as an infinite delay, not as a missing one
                costly_max_delay=float(by_stressor.delay.max()) if len(by_stressor) else np.nan,
                harmless_high=float(harmless.occupancy_high.max()) if len(harmless) else np.nan,
                n_harmless=int(len(harmless)),
                per_stressor="; ".join(
                    f"{k} {r.auroc:.2f}/{r.delay:.0f}" for k, r in by_stressor.iterrows()
                ),
            )
        )
    return rows


HEADER = [
    "grid",
    "σ_θ variant",
    "C1 > τ_low",
    "C1 > τ_high",
    "min AUROC of costly (> 20 %) C3 stressors",
    "max median delay",
    "High share, worst half costing < 5 % (n)",
    "per costly C3 stressor: AUROC / delay",
]


def table_row(r: dict) -> list:
    return [
        r["grid"],
        r["variant"],
        f"{100 * r['c1_above_low']:.1f} %",
        f"{100 * r['c1_above_high']:.1f} %",
        f"{r['costly_min_auroc']:.2f}",
        f"{r['costly_max_delay']:.0f}",
        f"{100 * r['harmless_high']:.1f} % ({r['n_harmless']})",
        r["per_stressor"].replace("/inf", "/never"),
    ]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/kappa_grids"))
    ap.add_argument("--variants", default="paper,nll+robust,epistemic@holdout,nll,epistemic")
    ap.add_argument(
        "--episodes", type=int, default=4, help="paired episodes per condition and configuration"
    )
    ap.add_argument("--grids", default="paper,mild")
    ap.add_argument("--checkpoint", default="nominal", help="the agent (a shipped name)")
    ap.add_argument(
        "--summary-only",
        action="store_true",
        help="re-read OUT/analysis_<grid> without running anything",
    )
    a = ap.parse_args(argv)
    rows = []
    for grid in a.grids.split(","):
        if a.summary_only:
            rows += summarise(a.out / f"analysis_{grid}", grid)
            continue
        for variant in a.variants.split(","):
            cmd = [
                "epistrap",
                "multirun",
                *GRIDS[grid],
                f"checkpoint={a.checkpoint}",
                f"agent_label={label(variant)}",
                *overrides(variant),
                f"episodes={a.episodes}",
                f"hydra.sweep.dir={a.out / grid / variant}",
            ]
            print(" ".join(cmd), flush=True)
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        subprocess.run(
            ["epistrap", "analyze", str(a.out / grid), "--out", str(a.out / f"analysis_{grid}")],
            check=True,
            stdout=subprocess.DEVNULL,
        )
        rows += summarise(a.out / f"analysis_{grid}", grid)
    df = pd.DataFrame(rows)
    df.to_csv(a.out / "summary.csv", index=False)
    cmd = f"python benchmarks/kappa_grids.py {' '.join(argv if argv is not None else sys.argv[1:])}"
    lines = [
        f"Written by `{cmd}` (shipped agent {a.checkpoint}, {a.episodes} paired episodes, one "
        "traced episode per condition and configuration).",
        "",
        md_table(HEADER, [table_row(r) for r in rows]),
    ]
    (a.out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
