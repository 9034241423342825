"""Training curves of several runs side by side: mean `episode_return_mean` of each run's
train_log.csv per frame window (a Markdown table) and one plot. Asks whether a policy that
reads the belief's (or the true θ's) feature columns learns as fast from scratch as
`robust_single`, which reads none.

    python benchmarks/belief_agent/curves.py robust_single=epistrap/assets/walker2d_robust_single \
        teacher_raw=benchmarks/results/belief_agent/rma_raw/teacher \
        --window 250000 --upto 2000000 --out benchmarks/results/belief_agent/curves.md

A run's log starts where it started (a resumed run's first rows are its parent's frames):
pass runs trained from scratch to compare early learning. The plot goes beside --out (.png).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib
import pandas as pd

from epistrap.api import md_table, read_run_csv

matplotlib.use("Agg")  # no display
RETURN = "episode_return_mean"  # the default column, shown as whole numbers


def window_means(run: Path, window: int, upto: float, column: str = RETURN) -> pd.Series:
    """Mean of a train_log column (default the training return) per ``window`` frames (labelled
    by the window's end), up to ``upto`` frames; NaN where a run's log lacks the column."""
    try:
        log = read_run_csv(run, "train_log.csv")  # or train_log.csv.gz (kept results)
    except FileNotFoundError as err:
        raise SystemExit(f"curves: {err}") from None
    log = log[log.frames <= upto]
    end = ((log.frames - 1) // window + 1) * window
    if column not in log:
        return pd.Series(float("nan"), index=end.unique())
    return log.groupby(end)[column].mean()


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("runs", nargs="+", metavar="LABEL=RUN_DIR")
    ap.add_argument("--window", type=int, default=250_000, help="frames per window")
    ap.add_argument("--upto", type=float, default=2e6, help="last frame shown")
    ap.add_argument("--column", default=RETURN, help="train_log.csv column (e.g. kl_lag)")
    ap.add_argument("--out", type=Path, required=True, help="Markdown table (plot beside, .png)")
    args = ap.parse_args()
    curves = {}
    for spec in args.runs:
        label, sep, run = spec.partition("=")
        if not sep:
            raise SystemExit(f"curves: {spec!r} is not LABEL=RUN_DIR")
        curves[label] = window_means(Path(run), args.window, args.upto, args.column)
    table = pd.DataFrame(curves)
    fmt = "{:,.0f}" if args.column == RETURN else "{:.4f}"
    rows = [
        [f"{int(f) / 1e6:.2f}M", *(fmt.format(v) if pd.notna(v) else "—" for v in table.loc[f])]
        for f in table.index
    ]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    text = md_table(["frames (window end)", *curves], rows)
    command = " ".join(["python benchmarks/belief_agent/curves.py", *args.runs])
    command += f" --window {args.window} --upto {int(args.upto)} --out {args.out}"
    command += "" if args.column == RETURN else f" --column {args.column}"
    what = "training return" if args.column == RETURN else f"`{args.column}`"
    per = f"Mean {what} per {args.window:,}-frame window."
    args.out.write_text(f"`{command}`\n\n{per}\n\n{text}\n")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for label, series in curves.items():
        ax.plot(series.index / 1e6, series.values, marker="o", label=label)
    ax.set(xlabel="frames (M)", ylabel=f"mean {what}", title="Learning from scratch")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out.with_suffix(".png"), dpi=120)
    print(text)


if __name__ == "__main__":
    main()
