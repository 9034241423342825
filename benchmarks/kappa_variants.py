"""σ_θ variants and the CUSUM baseline on the configurations of issue #11, and the T_pre study.

    python benchmarks/kappa_variants.py --out benchmarks/results/kappa_variants
    python benchmarks/kappa_variants.py --variants nll+robust,epistemic+robust,paper+robust \
        --no-t-pre --out benchmarks/results/kappa_variants_robust
    python benchmarks/kappa_variants.py --variants epistemic@holdout,nll@holdout,paper@holdout \
        --no-t-pre --out benchmarks/results/kappa_variants_holdout

For each ``kappa.sigma_theta`` in paper | nll | epistemic and each configuration (the paper's
representative `+stressor=combined`, and it with the observation half replaced by i.i.d. noise
σ 0.05 or the dynamics half by torso mass ×1.2 / friction ×0.5), `epistrap evaluate` with the
shipped agent, 10 paired episodes per condition, all traced; per stressed condition: the agent's
loss, post-onset κ, AUROC vs C1, median detection delay, detection rate, and the same for the
CUSUM baseline; C1 false alarms. Then the paper variant with T_pre = 1000 and 3000 on the
representative configuration (C1 false alarms vs pre-training seconds). Writes .csv and .md.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd
from kappa_grids import overrides  # beside this script: SIGMA[+STANDARDISE][@FLOOR] -> overrides
from machine_info import machine

from epistrap.api import compose_config, md_table

CONFIGS = {
    "combined (mask 1 + delay 1)": [],
    "noise 0.05 + delay 1": ["+observation=noise0_05"],
    "mask 1 + mass ×1.2": ["+dynamics=mass1_2"],
    "mask 1 + friction ×0.5": ["+dynamics=friction0_5"],
}


def run(overrides: list, episodes: int) -> list:
    from epistrap.api import evaluate_config as evaluate

    cfg = compose_config(
        "evaluate",
        [
            "+stressor=combined",
            *overrides,
            f"episodes={episodes}",
            f"trace_episodes={episodes}",
            "progress=false",
            "kappa_cache=none",
        ],
    )
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        s = evaluate(cfg, Path(d))
        wall = time.perf_counter() - t0
    R, v = s["R"], s["kappa_validity"]
    fa = v.get("C1_false_alarms", {})
    rows = []
    for c in ("C2", "C3", "C4"):
        rows.append(
            dict(
                condition=c,
                obs=s["observation_stressor"],
                dyn=s["dynamics_stressor"],
                loss_frac=1 - R[c] / R["C1"],
                kappa_post=s["kappa_mean_post_onset"][c],
                **{
                    k: v.get(c, {}).get(k)
                    for k in (
                        "auroc",
                        "median_delay",
                        "detection_rate",
                        "cusum_auroc",
                        "cusum_median_delay",
                    )
                },
                c1_above_low=fa.get("c1_frac_above_low"),
                c1_above_high=fa.get("c1_frac_above_high"),
                c1_cusum_per_1000=fa.get("c1_cusum_alarms_per_1000"),
                pretrain_s=s["timing"]["kappa_pretrain_s"],
                wall_s=wall,
            )
        )
    return rows


HEADER = [
    "σ_θ",
    "T_pre",
    "configuration",
    "condition",
    "stressor in force",
    "agent's loss",
    "post-onset κ",
    "AUROC vs C1",
    "median delay",
    "detected",
    "CUSUM AUROC",
    "CUSUM delay",
    "C1 > τ_low",
    "C1 > τ_high",
    "C1 CUSUM alarms /1000",
    "pre-training s",
]


def report(rows: list, cmd: str, commit: str, episodes: int) -> list:
    """The lines of the .md file: where it came from, then one table row per result row."""

    def f(x, d=2):
        return "n/a" if x is None or x != x else f"{x:.{d}f}"

    def pct(x):
        return f"{f(100 * x if x is not None else None, 1)} %"

    body = []
    for r in rows:
        half = {"C2": r["obs"], "C3": r["dyn"], "C4": f"{r['obs']} + {r['dyn']}"}[r["condition"]]
        body.append(
            [
                r["variant"],
                r["t_pre"],
                r["configuration"],
                r["condition"],
                half,
                f"{100 * r['loss_frac']:.0f} %",
                f(r["kappa_post"], 3),
                f(r["auroc"]),
                f(r["median_delay"], 0),
                f(r["detection_rate"]),
                f(r["cusum_auroc"]),
                f(r["cusum_median_delay"], 0),
                pct(r["c1_above_low"]),
                pct(r["c1_above_high"]),
                f(r["c1_cusum_per_1000"], 1),
                f(r["pretrain_s"]),
            ]
        )
    return [
        f"Measured by `{cmd}` at commit {commit} "
        f"(shipped nominal agent, {episodes} paired episodes per condition, all traced).",
        "",
        md_table(HEADER, body),
    ]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--out", default="benchmarks/results/kappa_variants")
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument(
        "--variants",
        default="paper,nll,epistemic",
        help="comma-separated σ_θ variants; VARIANT+robust adds kappa.standardise=robust, "
        "VARIANT@FLOOR sets kappa.noise_floor (e.g. epistemic@holdout)",
    )
    ap.add_argument("--no-t-pre", action="store_true", help="skip the T_pre study")
    args = ap.parse_args(argv)
    rows = []
    for variant in args.variants.split(","):
        for name, ov in CONFIGS.items():
            for r in run([*ov, *overrides(variant)], args.episodes):
                rows.append(
                    dict(study="variant", variant=variant, t_pre=300, configuration=name, **r)
                )
            print(variant, name, flush=True)
    for t_pre in () if args.no_t_pre else (1000, 3000):
        for r in run([f"kappa.t_pre={t_pre}"], args.episodes):
            rows.append(
                dict(
                    study="t_pre",
                    variant="paper",
                    t_pre=t_pre,
                    configuration="combined (mask 1 + delay 1)",
                    **r,
                )
            )
        print("t_pre", t_pre, flush=True)
    df = pd.DataFrame(rows)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(out.with_suffix(".csv"), index=False)
    cmd = " ".join(
        ["python benchmarks/kappa_variants.py", *(argv if argv is not None else sys.argv[1:])]
    )
    lines = report(rows, cmd, machine()["commit"], args.episodes)
    out.with_suffix(".md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
