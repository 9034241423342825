"""Throughput, side by side in one run: MuJoCo, gymnasium, epistrap evaluate (κ on/off), epistrap
train (lean/async/sync collectors) and — with the `bench` extra — SB3 PPO and sb3-contrib
RecurrentPPO.

    pip install -e ".[bench]"      # optional: stable-baselines3, sb3-contrib, pyinstrument
    python benchmarks/throughput.py --out benchmarks/results/throughput

Writes OUT.json and OUT.md (absolute figures, ratios, machine, threads, versions). Training
figures exclude start-up: frames/s between the end of batch `--warmup` and the last batch,
updates included. Every figure is measured here, in this process tree, one after the other.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
import warnings
from functools import partial
from pathlib import Path

from machine_info import gym_step_rate, machine  # noqa: F401  (machine: re-exported)

from epistrap.api import md_table

warnings.filterwarnings("ignore")
ROOT = Path(__file__).resolve().parents[1]


def mj_step_rate(seconds: float) -> float:
    import gymnasium as gym
    import mujoco

    env = gym.make("Walker2d-v5")
    env.reset(seed=0)
    m, d = env.unwrapped.model, env.unwrapped.data
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for _ in range(1000):
            mujoco.mj_step(m, d)
        n += 1000
    return n / (time.perf_counter() - t0)


def beside_gym(measure, seconds: float) -> dict:
    """``measure()`` with the gymnasium rate taken just before and after it: its ratio's own
    reference (this VM's speed drifts by up to 25 % within minutes; the run's first gymnasium
    figure alone made later rows look slower than they were)."""
    before = gym_step_rate(seconds)
    row = measure()
    row["gym_rate"] = (before + gym_step_rate(seconds)) / 2
    return row


def median_round(rounds: list) -> dict:
    """The round with the median ratio to its own gymnasium rate, all rounds' ratios beside."""
    ratios = [x["frames_per_s"] / x["gym_rate"] for x in rounds]
    mid = sorted(range(len(rounds)), key=lambda i: ratios[i])[len(rounds) // 2]
    return {**rounds[mid], "round_ratios": ratios}


def evaluate_rate(kappa: str, episodes: int) -> dict:
    from epistrap.api import compose_config
    from epistrap.api import evaluate_config as evaluate

    cfg = compose_config(
        "evaluate",
        [
            "+stressor=combined",
            f"kappa={kappa}",
            f"episodes={episodes}",
            "progress=false",
            "kappa_cache=none",
        ],
    )  # the uncached cost: a lone evaluate pre-trains κ
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        s = evaluate(cfg, Path(d))
        wall = time.perf_counter() - t0
    tm = s["timing"]
    return {
        "env_steps": tm["env_steps"],
        "wall_s": wall,
        "steps_per_s_total": tm["env_steps"] / wall,
        "steps_per_s_loop": tm["steps_per_s"],
        "policy_s": tm["policy_s"],
        "env_s": tm["env_s"],
        "kappa_s": tm["kappa_s"],
    }


def train_rate(collector: str, batches: int, warmup: int, extra: list) -> dict:
    import pandas as pd

    from epistrap.api import compose_config
    from epistrap.api import train_config as train

    fpb = 16 * 128
    cfg = compose_config(
        "train",
        [
            f"agent.collector={collector}",
            f"agent.total_frames={fpb * batches}",
            "progress=false",
            "agent.checkpoint_interval=0",
            *extra,
        ],
    )
    with tempfile.TemporaryDirectory() as d:
        train(cfg, Path(d))
        log = pd.read_csv(Path(d) / "train_log.csv")
    steady = log.iloc[warmup:]
    frames = steady.frames.iloc[-1] - log.frames.iloc[warmup - 1]
    wall = steady.wall_s.iloc[-1] - log.wall_s.iloc[warmup - 1]
    out = {
        "frames_per_s": frames / wall,
        "frames_per_batch": fpb,
        "batches": int(len(steady)),
        "collect_s_per_batch": float(steady.collect_s.mean()),
        "update_s_per_batch": float(steady.update_s.mean()),
    }
    if "collector_s" in steady and steady.collector_s.notna().all():  # the lean collectors
        out["collector_s_per_batch"] = float(steady.collector_s.mean())
    return out


class _Clock:
    """SB3 callback: wall time at every rollout start (so start-up can be excluded)."""

    def __new__(cls):
        from stable_baselines3.common.callbacks import BaseCallback

        class Clock(BaseCallback):
            def __init__(self):
                super().__init__()
                self.starts = []

            def _on_rollout_start(self):
                self.starts.append((time.perf_counter(), self.num_timesteps))

            def _on_step(self):
                return True

        return Clock()


def sb3_rate(recurrent: bool, cycles: int) -> dict:
    import gymnasium as gym
    import torch

    torch.set_num_threads(1)
    env = gym.make("Walker2d-v5")
    if recurrent:
        from sb3_contrib import RecurrentPPO

        model = RecurrentPPO(
            "MlpLstmPolicy", env, n_steps=512, batch_size=128, n_epochs=10, seed=0, verbose=0
        )
        n_steps = 512
    else:
        from stable_baselines3 import PPO

        model = PPO("MlpPolicy", env, n_steps=2048, batch_size=64, n_epochs=10, seed=0, verbose=0)
        n_steps = 2048
    clock = _Clock()
    model.learn(total_timesteps=n_steps * (cycles + 1) + 1, callback=clock)
    (t1, f1), (t2, f2) = clock.starts[1], clock.starts[-1]
    return {
        "frames_per_s": (f2 - f1) / (t2 - t1),
        "n_steps": n_steps,
        "cycles_timed": len(clock.starts) - 2,
    }


def _issue_ratios(r: dict, gym_rate: float) -> list[str]:
    """The three ratios of issue #24 (targets: sweep <= 1.3x its floor, evaluate's loop >= 0.80
    and async training >= 0.85 of the gymnasium rate), measured in this run."""
    out = []
    if "sweep" in r:
        out.append(f"- sweep: {r['sweep']['ratio_to_floor']:.2f}× its floor (target ≤ 1.3×)")

    def ref(row: dict) -> float:
        return row.get("gym_rate", gym_rate)

    if "evaluate_kappa_on" in r:
        e = r["evaluate_kappa_on"]
        out.append(f"- evaluate (κ on), rollout loop: {e['steps_per_s_loop'] / ref(e):.2f}× gym "
                   "(target ≥ 0.80×)")  # fmt: skip
    if "train_async" in r:
        torchrl = r["train_async"]["frames_per_s"] / ref(r["train_async"])
        key = "train_lean" if "train_lean" in r else "train_async"
        t = r[key]
        g = ref(t)
        what = "`agent.collector=lean`" if key == "train_lean" else "`agent.collector=async`"
        rounds = t.get("round_ratios")
        each = f", rounds {' / '.join(f'{x:.2f}' for x in rounds)}" if rounds else ""
        out.append(f"- async training ({what}): {t['frames_per_s'] / g:.2f}× one core's gym rate "
                   f"(target ≥ 0.85×{each}; TorchRL's async collector {torchrl:.2f}×)")  # fmt: skip
        fpb, upd = t.get("frames_per_batch", 2048), t["update_s_per_batch"]
        if "collector_s_per_batch" in t:  # the worker's own time, beside the update
            own = t["collector_s_per_batch"]
            out.append(f"  - its collector, beside the update: {fpb / own / g:.2f}× "
                       f"({own:.3f} s per batch in the worker)")  # fmt: skip
        # the async loop's bounds: the update alone (on its core), and how long it waits for data
        out.append(f"  - the update alone caps it at {fpb / upd / g:.2f}× "
                   f"({upd:.2f} s per {fpb:,}-frame batch)")  # fmt: skip
        wait = t["collect_s_per_batch"]  # the learner waits this for the worker's next batch
        out.append(f"  - the learner waits {wait:.2f} s per batch for the collector")
    return [*out, ""] if out else []


def table(res: dict) -> str:
    r, rows = res["results"], []
    ref = r.get("sb3_recurrent_ppo", {}).get("frames_per_s")
    ppo = r.get("sb3_ppo", {}).get("frames_per_s")
    gym_rate = r["gym_step"]["steps_per_s"]

    def ratio(x, base):
        return f"{x / base:.1f}×" if base else "n/a"

    rows.append(
        (
            "MuJoCo `mj_step` (Walker2d model, 1 process)",
            f"{r['mj_step']['steps_per_s']:,.0f} steps/s",
            "",
        )
    )
    rows.append(
        (
            "gymnasium `Walker2d-v5.step`, random actions, no early termination",
            f"{gym_rate:,.0f} steps/s",
            "1.00× (reference)",
        )
    )
    for k in ("on", "off") if "evaluate_kappa_on" in r else ():
        e = r[f"evaluate_kappa_{k}"]
        rows.append(
            (
                f"`epistrap evaluate +stressor=combined` κ {k} (whole command)",
                f"{e['steps_per_s_total']:,.0f} env steps/s",
                f"{e['steps_per_s_total'] / e.get('gym_rate', gym_rate):.2f}× gym",
            )
        )
        rows.append(
            (
                f"  same, rollout loop only (κ {k})",
                f"{e['steps_per_s_loop']:,.0f} env steps/s",
                f"{e['steps_per_s_loop'] / e.get('gym_rate', gym_rate):.2f}× gym",
            )
        )
    for k in ("lean", "async", "async_torchrl", "async_collect", "lean_sync", "sync",
              "sync_torchrl"):  # fmt: skip
        if f"train_{k}" not in r:
            continue
        t = r[f"train_{k}"]
        collector = k if k.startswith("lean") else k.split("_")[0]
        what = (
            f"`epistrap train agent.collector={collector}` (LSTM-PPO defaults, incl. updates)"
            if "_" not in k or k == "lean_sync"
            else "  same, `agent.epochs=1 agent.num_minibatches=1` (another policy's collection)"
            if k.endswith("collect")
            else "  same, `agent.impl=torchrl` (ClipPPOLoss and TorchRL policy modules)"
        )
        rows.append(
            (
                what,
                f"{t['frames_per_s']:,.0f} frames/s ({t['update_s_per_batch']:.2f} s update, "
                f"{t['collect_s_per_batch']:.2f} s collect per batch"
                + (
                    f"; the collector's own {t['collector_s_per_batch']:.2f} s)"
                    if "collector_s_per_batch" in t
                    else ")"
                ),  # fmt: skip
                f"{t['frames_per_s'] / t.get('gym_rate', gym_rate):.2f}× gym, "
                f"{ratio(t['frames_per_s'], ref)} RecurrentPPO, "
                f"{ratio(t['frames_per_s'], ppo)} SB3 PPO",
            )
        )
    if "sweep" in r:
        sw = r["sweep"]
        rows.append(
            (
                f"`epistrap multirun` ({sw['n_jobs_run']} jobs, {sw['jobs']} workers, "
                f"{sw['env_steps']:,} env steps)",
                f"{sw['wall_s']:.0f} s; floor {sw['floor_s']:.0f} s = steps / "
                f"({sw['jobs']} x {sw['gym_rate']:,.0f} gym steps/s)",
                f"{sw['ratio_to_floor']:.2f}× its floor",
            )
        )
    if ppo:
        rows.append(
            ("SB3 PPO MlpPolicy (n_steps 2048, batch 64, 10 epochs)", f"{ppo:,.0f} frames/s", "")
        )
    if ref:
        rows.append(
            (
                "sb3-contrib RecurrentPPO MlpLstmPolicy (batch 128, 10 epochs)",
                f"{ref:,.0f} frames/s",
                "",
            )
        )
    m = res["machine"]
    return "\n".join(
        [
            *_issue_ratios(r, gym_rate),
            f"Measured by `{res['command']}` at commit {m['commit']} on {m['cores']} cores "
            f"({m['cpu']}), torch threads 1; versions: "
            + ", ".join(f"{k} {v}" for k, v in m["versions"].items())
            + ".",
            "",
            md_table(["what", "figure", "ratio"], [list(r) for r in rows]),
            "",
        ]
    )


def train_rows(r: dict, args, gap: float) -> None:
    """The training rows; the two async layouts (lean, TorchRL's) in alternating rounds."""

    def one(collector: str, extra: list) -> dict:
        return beside_gym(partial(train_rate, collector, args.batches, args.warmup, extra), gap)

    rounds: dict = {"lean": [], "async": []}
    for i in range(args.rounds):
        for k in ("lean", "async") if i % 2 == 0 else ("async", "lean"):
            rounds[k].append(one(k, []))
            t = rounds[k][-1]
            print(f"train {k} (round {i + 1}): {t['frames_per_s'] / t['gym_rate']:.2f}x gym",
                  flush=True)  # fmt: skip
    r["train_lean"], r["train_async"] = (median_round(rounds[k]) for k in ("lean", "async"))
    r["train_lean_sync"] = one("lean_sync", [])
    r["train_sync"] = one("sync", [])
    for k in ("async", "sync"):
        r[f"train_{k}_torchrl"] = one(k, ["agent.impl=torchrl"])
    # the async loop with an update ~1/80 of the default's (its policy, episodes differ)
    r["train_async_collect"] = one("async", ["agent.epochs=1", "agent.num_minibatches=1"])
    for k in ("lean_sync", "sync", "async_torchrl", "sync_torchrl", "async_collect"):
        t = r[f"train_{k}"]
        print(f"train {k}: {t['frames_per_s'] / t['gym_rate']:.2f}x gym", flush=True)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--out", default="benchmarks/results/throughput", help="output path stem (.json and .md)"
    )
    ap.add_argument(
        "--seconds", type=float, default=5.0, help="seconds per raw step-rate measurement"
    )
    ap.add_argument("--episodes", type=int, default=10, help="evaluate episodes per condition")
    ap.add_argument(
        "--batches", type=int, default=30, help="training batches (2048 frames each) per run"
    )
    ap.add_argument("--warmup", type=int, default=3, help="training batches excluded as start-up")
    ap.add_argument(
        "--rounds",
        type=int,
        default=3,
        help="alternating rounds of the two async layouts (median reported)",
    )
    ap.add_argument("--sb3-cycles", type=int, default=3, help="SB3 rollout+update cycles timed")
    ap.add_argument("--skip", nargs="*", default=[], help="parts to skip: evaluate train sweep sb3")
    ap.add_argument(
        "--sweep-grid", nargs="*", default=[],
        help="multirun overrides of the sweep row (default: the paper's 120 configurations)",
    )  # fmt: skip
    args = ap.parse_args(argv)
    res = {
        "command": "python benchmarks/throughput.py "
        + " ".join(argv if argv is not None else sys.argv[1:]),
        "machine": machine(),
        "results": {},
    }
    r = res["results"]
    r["mj_step"] = {"steps_per_s": mj_step_rate(args.seconds)}
    r["gym_step"] = {"steps_per_s": gym_step_rate(args.seconds)}
    print(
        f"mj_step {r['mj_step']['steps_per_s']:,.0f}/s, gym {r['gym_step']['steps_per_s']:,.0f}/s",
        flush=True,
    )
    gap = args.seconds / 2  # each row's own gymnasium reference: this long before and after
    if "evaluate" not in args.skip:
        for k, kappa in (("on", "ensemble"), ("off", "none")):
            e = beside_gym(partial(evaluate_rate, kappa, args.episodes), gap)
            r[f"evaluate_kappa_{k}"] = e
            loop = e["steps_per_s_loop"] / e["gym_rate"]
            print(f"evaluate kappa {k}: {loop:.2f}x gym", flush=True)
    if "train" not in args.skip:
        train_rows(r, args, gap)
    if "sweep" not in args.skip:
        from sweep_floor import run as sweep_run

        r["sweep"] = sweep_run(args.sweep_grid, 2, args.seconds)
        print(f"sweep: {r['sweep']['ratio_to_floor']:.2f}x its floor", flush=True)
    if "sb3" not in args.skip:
        try:
            r["sb3_ppo"] = sb3_rate(False, args.sb3_cycles)
            r["sb3_recurrent_ppo"] = sb3_rate(True, args.sb3_cycles)
            print(
                f"sb3 ppo {r['sb3_ppo']['frames_per_s']:,.0f}, "
                f"recurrent {r['sb3_recurrent_ppo']['frames_per_s']:,.0f}"
            )
        except ImportError:
            print(
                "stable-baselines3 / sb3-contrib not installed (pip install -e '.[bench]'): "
                "SB3 rows skipped"
            )
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".json").write_text(json.dumps(res, indent=2))
    out.with_suffix(".md").write_text(table(res))
    print(table(res))


if __name__ == "__main__":
    main()
