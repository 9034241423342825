"""Can an expert take over from a base policy at a stressor's onset? (#36, design 6's premise)

The distilling trainer (``agent.trainer=ppo_distil``) clones the expert's actions on the states
the learner visits, the expert's memory run along on the same observations. Those targets are
only worth cloning where the expert, handed the controls there, would walk. This runs, per
onset, three greedy controllers on one fixed stressor (default ``+stressor=gear``): the base
policy alone, the expert alone, and the base until the onset then the expert (both memories fed
every observation and the previous action really sent), and prints return and falls.

    R=benchmarks/results/issue36
    python benchmarks/learners/handover.py --base $R/paper_hard/checkpoint.pt \
        --expert $R/gear06_cap/checkpoint.pt --onsets 0 50 100 200 --out handover.csv
"""

from __future__ import annotations

import argparse
import itertools
import sys
from pathlib import Path

import pandas as pd
import torch

from epistrap.api import EpistrapError, atomic_write_csv, compose_config, load_policy, make_env

MODES = ("base", "expert", "handover")


def episode(env, base, expert, mode: str, onset: int, seed: int) -> tuple[float, bool]:
    """One greedy episode; (return, fell)."""
    obs, _ = env.reset(seed=seed)
    rb, re_ = base.runner(1), expert.runner(1)
    ret = 0.0
    for t in itertools.count():
        a_base, a_expert = rb.act(obs[None]), re_.act(obs[None])
        a = a_base if mode == "base" or (mode == "handover" and t < onset) else a_expert
        rb.sent([0], a)
        re_.sent([0], a)
        obs, r, terminated, truncated, _ = env.step(a[0])
        ret += float(r)
        if terminated or truncated:  # the env's time limit ends every episode
            return ret, bool(terminated)


def run(args) -> pd.DataFrame:
    torch.set_num_threads(1)
    base, expert = load_policy(args.base), load_policy(args.expert)
    rows = []
    for onset in args.onsets:
        cfg = compose_config("train", [f"+stressor={args.stressor}", f"stressor.onset={onset}"])
        env = make_env(cfg.env, cfg.stressor, cfg.stressor.condition)
        for mode in MODES:
            for k in range(args.episodes):
                ret, fell = episode(env, base, expert, mode, onset, args.seed + k)
                rows.append({"onset": onset, "mode": mode, "episode": k, "return": ret,
                             "fell": fell})  # fmt: skip
        env.close()
    return pd.DataFrame(rows)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--base", required=True, help="checkpoint.pt acting before the onset")
    p.add_argument("--expert", required=True, help="checkpoint.pt acting from the onset on")
    p.add_argument("--stressor", default="gear", help="a conf/stressor option (default gear)")
    p.add_argument("--onsets", type=int, nargs="+", default=[50, 200])
    p.add_argument("--episodes", type=int, default=8)
    p.add_argument("--seed", type=int, default=1000)
    p.add_argument("--out", type=Path, help="per-episode CSV (optional)")
    args = p.parse_args()
    try:
        df = run(args)
    except EpistrapError as e:
        sys.exit(f"handover: {e}")
    if args.out:
        atomic_write_csv(df, args.out)
    summary = df.groupby(["onset", "mode"], sort=False).agg(
        ret=("return", "mean"), falls=("fell", "mean"), episodes=("fell", "size")
    )
    print(summary.round(2).to_string())


if __name__ == "__main__":
    main()
