"""Cost of kappa: per-step evaluation time with and without the kappa estimator (issue #3 target:
kappa adds < 10 %). Same checkpoint, configuration, paired seeds; kappa pre-training (a one-off
of T_pre steps + a small fit) is reported separately.

    python benchmarks/kappa_cost.py                       # shipped reference agent
    python benchmarks/kappa_cost.py --checkpoint PATH --episodes 10 --repeats 3
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import torch


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--checkpoint", default=None, help="checkpoint.pt (default: shipped reference agent)"
    )
    ap.add_argument(
        "--episodes", type=int, default=10, help="paired episodes per condition (x4 envs)"
    )
    ap.add_argument("--repeats", type=int, default=3, help="timing repeats; the median is reported")
    ap.add_argument("--out", default="benchmarks/results/kappa_cost.json")
    args = ap.parse_args()
    warnings.filterwarnings("ignore")
    torch.set_num_threads(1)
    from epistrap.api import (
        compose_config,
        load_policy,
        pretrain_kappa,
        reference_checkpoint,
        run_conditions,
    )

    over = ["+stressor=combined", f"episodes={args.episodes}", "progress=false"]
    cfg = compose_config("evaluate", over)
    ckpt = Path(args.checkpoint) if args.checkpoint else reference_checkpoint()
    policy = load_policy(ckpt, 17)
    t0 = time.perf_counter()
    est = pretrain_kappa(cfg.kappa, cfg.env, policy.runner, 17, 6, 0)
    t_pretrain = time.perf_counter() - t0
    per_step = {"none": [], "ensemble": []}
    overhead_internal = []
    for _ in range(args.repeats):
        for name, e in (("none", None), ("ensemble", est)):
            t0 = time.perf_counter()
            eps, _, timing = run_conditions(
                cfg,
                policy,
                conditions=list(cfg.conditions),
                episodes=args.episodes,
                estimator=e,
                trace_episodes=0,
                tau_low=0.2,
                tau_high=0.5,
                progress=False,
            )
            per_step[name].append((time.perf_counter() - t0) / timing["env_steps"])
            if e is not None:
                overhead_internal.append(timing["kappa_overhead_frac"])
    med = {k: float(np.median(v)) for k, v in per_step.items()}
    result = {
        "checkpoint": str(ckpt),
        "envs_in_batch": 4 * args.episodes,
        "us_per_env_step_without_kappa": med["none"] * 1e6,
        "us_per_env_step_with_kappa": med["ensemble"] * 1e6,
        "kappa_added_frac_wall": med["ensemble"] / med["none"] - 1.0,
        "kappa_added_frac_timed_sections": float(np.median(overhead_internal)),
        "kappa_pretrain_s_one_off": t_pretrain,
        "command": " ".join([Path(sys.executable).name, *sys.argv]),
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=2))
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
