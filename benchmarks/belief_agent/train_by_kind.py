"""Mean training return per stressor kind of randomised training runs, side by side, each over
its own frame window (train_episodes.csv[.gz]: C1 = nominal, C2 = its observation kind, C3 = its
dynamics kind, C4 = "both: " its dynamics kind). Asks whether a policy that reads θ (the RMA
teacher, the belief agents) does better than one that does not on the episodes θ describes.

    python benchmarks/belief_agent/train_by_kind.py \
        robust_single=epistrap/assets/walker2d_robust_single:2.9e6:3.4e6 \
        teacher=benchmarks/results/belief_agent/rma/teacher:4.4e6:4.9e6 \
        --out benchmarks/results/belief_agent/rma/by_kind.md
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from epistrap.api import md_table


def episodes(run: Path) -> pd.DataFrame:
    for name in ("train_episodes.csv", "train_episodes.csv.gz"):
        if (run / name).is_file():
            return pd.read_csv(run / name)
    raise SystemExit(f"train_by_kind: no train_episodes.csv[.gz] in {run}")


def by_kind(d: pd.DataFrame, lo: float, hi: float) -> pd.Series:
    d = d[(d.frames > lo) & (d.frames <= hi)].copy()
    head = lambda col: d[col].astype(str).str.split(":").str[0]  # noqa: E731
    d["kind"] = "nominal"
    d.loc[d.condition == "C2", "kind"] = head("observation_stressor")
    d.loc[d.condition == "C3", "kind"] = head("dynamics_stressor")
    both = d.condition == "C4"  # joint draws: both halves at once, named by the dynamics kind
    d.loc[both, "kind"] = "both: " + head("dynamics_stressor")[both]
    out = d.groupby("kind")["return"].mean()
    out["episodes"] = len(d)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", help="LABEL=RUN_DIR:FROM_FRAMES:TO_FRAMES")
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args()
    cols = {}
    for spec in a.runs:
        label, rest = spec.split("=", 1)
        run, lo, hi = rest.rsplit(":", 2)
        cols[f"{label} ({float(lo) / 1e6:.1f}–{float(hi) / 1e6:.1f}M)"] = by_kind(
            episodes(Path(run)), float(lo), float(hi)
        )
    t = pd.DataFrame(cols)
    rows = [[k, *(f"{v:,.0f}" for v in r)] for k, r in t.iterrows()]
    cmd = "python benchmarks/belief_agent/train_by_kind.py " + " ".join(a.runs) + f" --out {a.out}"
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(f"```bash\n{cmd}\n```\n\n{md_table(['kind', *t.columns], rows)}\n")
    print(md_table(["kind", *t.columns], rows))


if __name__ == "__main__":
    main()
