"""How epistrap's costs scale (issue #8, item 3), measured side by side in one run of this script.

    python benchmarks/scaling.py --out benchmarks/results/scaling
    python benchmarks/scaling.py --skip sweep        # parts: sweep evaluate train memory

- sweep: wall time of `epistrap multirun` on the same subset of the paper grid with
  hydra.launcher.n_jobs=1 and 2 (fresh κ cache each), then n_jobs=2 again with the cache warm;
  and the full 120-job paper sweep (cold cache) with the default launcher.
- evaluate: `epistrap evaluate +stressor=combined` wall time and env steps/s vs episodes per
  condition and vs ensemble size M (κ cache off, so pre-training is included).
- train: frames/s (async collector, incl. updates, start-up batches excluded) vs agent.num_envs
  at a fixed 2048 frames per batch (rollout_len = 2048 / num_envs).
- memory: training frames/s and parameter count of LSTM, GRU and LRU agents (issue #12).
Writes ``--out``.json and ``--out``.md (absolute figures and ratios, machine, versions).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from throughput import machine, train_rate  # beside this script

from epistrap.api import compose_config, md_table

ROOT = Path(__file__).resolve().parents[1]

SUBSET = ["+observation=mask1,mask3", "+dynamics=delay1,mass1_5,gear0_6", "seed=0,1,2,3"]  # 24 jobs


def sweep_wall(overrides: list, cache: Path) -> dict:
    with tempfile.TemporaryDirectory() as d:
        env = {**os.environ, "EPISTRAP_CACHE_DIR": str(cache)}
        t0 = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, "-m", "epistrap.cli", "multirun", f"hydra.sweep.dir={d}", *overrides],
            cwd=ROOT,
            env=env,
            capture_output=True,
            text=True,
        )
        wall = time.perf_counter() - t0
        jobs = len(list(Path(d).glob("*/summary.json")))
    if proc.returncode:
        raise SystemExit(f"multirun failed: {proc.stderr.strip().splitlines()[-1:]}")
    return {"overrides": overrides, "jobs": jobs, "wall_s": wall, "s_per_job": wall / max(jobs, 1)}


def evaluate_cost(overrides: list) -> dict:
    from epistrap.api import evaluate_config as evaluate

    cfg = compose_config(
        "evaluate", ["+stressor=combined", "progress=false", "kappa_cache=none", *overrides]
    )
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        s = evaluate(cfg, Path(d))
        wall = time.perf_counter() - t0
    tm = s["timing"]
    return {
        "overrides": overrides,
        "wall_s": wall,
        "env_steps": tm["env_steps"],
        "steps_per_s_total": tm["env_steps"] / wall,
        "steps_per_s_loop": tm["steps_per_s"],
        "kappa_pretrain_s": tm["kappa_pretrain_s"],
        "kappa_s": tm["kappa_s"],
    }


def param_count(agent: str) -> int:
    import torch
    from torchrl.data import Bounded

    from epistrap.api import build_agent

    cfg = compose_config("train", [f"agent={agent}"])
    spec = Bounded(-torch.ones(6), torch.ones(6), shape=(6,))
    a = build_agent(cfg.agent, 17, spec)
    return sum(
        p.numel()
        for p in {id(p): p for p in [*a.actor.parameters(), *a.critic.parameters()]}.values()
    )


def table(res: dict) -> str:
    r, out = res["results"], []
    m = res["machine"]
    out.append(
        f"Measured by `{res['command']}` at commit {m['commit']} on {m['cores']} cores "
        f"({m['cpu']}); versions: "
        + ", ".join(f"{k} {v}" for k, v in m["versions"].items())
        + ".\n"
    )
    if "sweep" in r:
        s = r["sweep"]
        base = s["subset_n_jobs_1"]["wall_s"]
        rows = []
        for k, label in (
            ("subset_n_jobs_1", "24-job subset, `hydra.launcher.n_jobs=1`, cold κ cache"),
            ("subset_n_jobs_2", "same subset, `n_jobs=2`, cold κ cache"),
            ("subset_n_jobs_2_warm", "same subset, `n_jobs=2`, κ cache warm"),
            ("paper", "paper sweep (120 jobs, default launcher), cold κ cache"),
        ):
            if k in s:
                x = s[k]
                sp = f"{base / x['wall_s'] * x['jobs'] / s['subset_n_jobs_1']['jobs']:.2f}×"
                rows.append(
                    [label, str(x["jobs"]), f"{x['wall_s']:.0f} s", f"{x['s_per_job']:.2f}", sp]
                )
        header = ["sweep", "jobs", "wall", "s per job", "speed-up vs n_jobs=1"]
        out += [md_table(header, rows), ""]
    if "evaluate" in r:
        rows = [
            [
                " ".join(x["overrides"]),
                f"{x['env_steps']:,}",
                f"{x['wall_s']:.1f} s",
                f"{x['steps_per_s_total']:,.0f}",
                f"{x['kappa_pretrain_s']:.2f} s",
            ]
            for x in r["evaluate"]
        ]
        header = [
            "evaluate `+stressor=combined`",
            "env steps",
            "wall",
            "env steps/s (whole)",
            "κ pre-training",
        ]
        out += [md_table(header, rows), ""]
    if "train" in r:
        base = next((x["frames_per_s"] for x in r["train"] if x["num_envs"] == 16), None)
        rows = [
            [
                f"num_envs={x['num_envs']}, rollout_len={x['rollout_len']}",
                f"{x['frames_per_s']:,.0f}",
                f"{x['update_s_per_batch']:.2f}",
                f"{x['collect_s_per_batch']:.2f}",
                f"{x['frames_per_s'] / base:.2f}×" if base else "",
            ]
            for x in r["train"]
        ]
        header = [
            "train (async, 2048 frames/batch)",
            "frames/s",
            "update s/batch",
            "wait for collector s/batch",
            "vs 16 envs",
        ]
        out += [md_table(header, rows), ""]
    if "memory" in r:
        base = r["memory"][0]["frames_per_s"]
        rows = [
            [
                x["agent"],
                f"{x['params']:,}",
                f"{x['frames_per_s']:,.0f}",
                f"{x['frames_per_s'] / base:.2f}×",
            ]
            for x in r["memory"]
        ]
        header = ["memory", "parameters (actor + critic)", "train frames/s (async)", "vs LSTM"]
        out += [md_table(header, rows), ""]
    return "\n".join(out)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--out", default="benchmarks/results/scaling", help="output path stem (.json and .md)"
    )
    ap.add_argument(
        "--batches", type=int, default=15, help="training batches per train measurement"
    )
    ap.add_argument(
        "--skip", nargs="*", default=[], help="parts to skip: sweep evaluate train memory paper"
    )
    args = ap.parse_args(argv)
    res = {
        "command": "python benchmarks/scaling.py "
        + " ".join(argv if argv is not None else sys.argv[1:]),
        "machine": machine(),
        "results": {},
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.with_suffix(".json").exists():  # parts skipped this time keep their last figures
        res["results"] = json.loads(out.with_suffix(".json").read_text()).get("results", {})
        res["command"] += (
            f" (parts {', '.join(args.skip)} from the previous run)" if args.skip else ""
        )
    r = res["results"]

    def save():
        out.with_suffix(".json").write_text(json.dumps(res, indent=2))
        out.with_suffix(".md").write_text(table(res))

    if "train" not in args.skip:
        r["train"] = []
        for n in (8, 16, 32, 64):
            x = train_rate(
                "async", args.batches, 3, [f"agent.num_envs={n}", f"agent.rollout_len={2048 // n}"]
            )
            r["train"].append({"num_envs": n, "rollout_len": 2048 // n, **x})
            print(f"train num_envs={n}: {x['frames_per_s']:,.0f} frames/s", flush=True)
            save()
    if "memory" not in args.skip:
        r["memory"] = []
        for agent in ("lstm_ppo", "gru_ppo", "lru_ppo"):
            x = train_rate("async", args.batches, 3, [f"agent={agent}"])
            r["memory"].append({"agent": agent, "params": param_count(agent), **x})
            print(f"memory {agent}: {x['frames_per_s']:,.0f} frames/s", flush=True)
            save()
    if "evaluate" not in args.skip:
        r["evaluate"] = []
        for ov in (
            ["episodes=2"],
            ["episodes=8"],
            ["episodes=32"],
            ["kappa.members=1"],
            ["kappa.members=5"],
            ["kappa.members=10"],
            ["kappa=none"],
        ):
            x = evaluate_cost(ov)
            r["evaluate"].append(x)
            print(f"evaluate {ov}: {x['wall_s']:.1f} s", flush=True)
            save()
    if "sweep" not in args.skip:
        r["sweep"] = {}
        with (
            tempfile.TemporaryDirectory() as c1,
            tempfile.TemporaryDirectory() as c2,
            tempfile.TemporaryDirectory() as c3,
        ):
            r["sweep"]["subset_n_jobs_1"] = sweep_wall(
                [*SUBSET, "hydra.launcher.n_jobs=1"], Path(c1)
            )
            save()
            r["sweep"]["subset_n_jobs_2"] = sweep_wall(
                [*SUBSET, "hydra.launcher.n_jobs=2"], Path(c2)
            )
            r["sweep"]["subset_n_jobs_2_warm"] = sweep_wall(
                [*SUBSET, "hydra.launcher.n_jobs=2"], Path(c2)
            )
            save()
            if "paper" not in args.skip:
                r["sweep"]["paper"] = sweep_wall([], Path(c3))
        for k, v in r["sweep"].items():
            print(f"sweep {k}: {v['jobs']} jobs in {v['wall_s']:.0f} s", flush=True)
    save()
    print(table(res))


if __name__ == "__main__":
    main()
