"""Where training's collection time goes: the trainer's own collector, alone (no update).

    python benchmarks/profile_collect.py --out benchmarks/results/issue24/profile_collect_lean.md
    python benchmarks/profile_collect.py --checkpoint nominal ...   # a trained policy's episodes

The collector is the one `epistrap train` builds (LSTM-PPO defaults, `agent.collector=sync`,
so it runs in this process and nothing else runs beside it), from fresh weights (the early
training the throughput rows measure) or a shipped checkpoint's (long episodes, few resets).
Timers around Walker2d's own `step`, the gymnasium vector env's `step` and the policy's
forward split each batch's wall time into: the simulator's step (what gymnasium's rate
measures), epistrap's wrappers and the vector env, the policy, and the rest (TorchRL's env
wrapper, transforms, resets, the collector's tensordicts). The gymnasium rate is measured in the
same run, before and after (benchmarks/throughput.py's `gym_step_rate`). Each weight setting runs
TorchRL's collector (`sync`) and the lean one (`lean_sync`, the same policy code on the gymnasium
vector env directly).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from throughput import gym_step_rate, machine  # beside this script

from epistrap.api import compose_config, md_table

#: what the time outside the simulator, the vector env and the policy is, per collector
REST = {
    "sync": "TorchRL env, transforms, resets, collector",
    "lean_sync": "the lean collector's batch writes",
}


class Timer:
    """Wraps ``owner.name`` with a perf_counter accumulator (``seconds``, ``calls``)."""

    def __init__(self, owner, name: str):
        self.owner, self.name, self.inner = owner, name, getattr(owner, name)
        self.seconds, self.calls = 0.0, 0

        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return self.inner(*args, **kwargs)
            finally:
                self.seconds += time.perf_counter() - t0
                self.calls += 1

        setattr(owner, name, timed)

    def restore(self) -> None:
        setattr(self.owner, self.name, self.inner)


def collect(batches: int, checkpoint: str | None, kind: str = "sync") -> dict:
    """Collection alone over ``batches`` batches after one warm-up batch, with the split;
    ``kind`` sync (TorchRL's Collector) or lean_sync (agents/lean_collector.py)."""
    import gymnasium as gym
    import torch
    from gymnasium.envs.mujoco.walker2d_v5 import Walker2dEnv

    from epistrap.api import FusedPolicy, LeanRollout, make_trainer

    torch.set_num_threads(1)
    cfg = compose_config(
        "train", [f"agent.collector={kind}", "progress=false", "agent.checkpoint_interval=0"]
    )
    trainer = make_trainer(cfg, Path(tempfile.mkdtemp()))
    if checkpoint:
        from epistrap.api import load_checkpoint, resolve_checkpoint

        trainer.agent.actor.load_state_dict(
            load_checkpoint(resolve_checkpoint(checkpoint)[0])["actor"]
        )
    collector = trainer.make_collector(trainer.frames_per_batch * (batches + 2))
    batches_it = iter(collector)
    next(batches_it)  # warm-up: env construction, first resets
    timers = {
        "sim": Timer(Walker2dEnv, "step"),
        "vector": Timer(gym.vector.SyncVectorEnv, "step"),
        "policy": Timer(LeanRollout, "_policy")
        if kind == "lean_sync"
        else Timer(FusedPolicy, "forward"),
    }
    frames, done, t0 = 0, 0, time.perf_counter()
    for _ in range(batches):
        batch = next(batches_it)
        frames += batch.numel()
        done += int(batch["next", "done"].sum())
    wall = time.perf_counter() - t0
    for t in timers.values():
        t.restore()
    collector.shutdown()
    sim, vec, pol = (timers[k].seconds for k in ("sim", "vector", "policy"))
    return {
        "frames": frames,
        "wall_s": wall,
        "frames_per_s": frames / wall,
        "episodes_ended": done,
        "frames_per_episode": frames / max(done, 1),
        "split_s": {
            "walker2d step": sim,
            "epistrap wrappers + vector env": vec - sim,
            "policy forward": pol,
            REST[kind]: wall - vec - pol,
        },
    }


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--out", default="benchmarks/results/issue24/profile_collect_lean.md")
    ap.add_argument("--batches", type=int, default=20, help="timed 2048-frame batches per run")
    ap.add_argument("--checkpoint", nargs="*", default=[None, "nominal"],
                    help="policy weights per run: none (fresh) or a checkpoint= value")  # fmt: skip
    ap.add_argument("--collector", nargs="*", default=["sync", "lean_sync"],
                    help="agent.collector per run: sync (TorchRL) and/or lean_sync")  # fmt: skip
    ap.add_argument("--seconds", type=float, default=5.0, help="seconds of the gymnasium rate")
    args = ap.parse_args(argv)
    before = gym_step_rate(args.seconds)
    runs = {}
    for ck in args.checkpoint:
        ck = None if ck in (None, "none") else ck
        for col in args.collector:
            name = f"{ck or 'fresh weights'}, {col}"
            runs[name] = r = collect(args.batches, ck, col)
            print(f"{name}: {r['frames_per_s']:,.0f} frames/s ({r['frames_per_s'] / before:.2f}x)")
    gym_rate = (before + gym_step_rate(args.seconds)) / 2  # the run's reference: before and after
    rows = []
    for name, r in runs.items():
        for part, s in r["split_s"].items():
            rows.append([name, part, f"{1e6 * s / r['frames']:.0f}", f"{s / r['wall_s']:.0%}"])
        rate = f"{r['frames_per_s']:,.0f} frames/s = {r['frames_per_s'] / gym_rate:.2f}× gym"
        rows.append([name, "**collection alone**", f"{1e6 * r['wall_s'] / r['frames']:.0f}", rate])
    m = machine()
    text = (
        f"Measured by `python benchmarks/profile_collect.py --out {args.out}` at commit "
        f"{m.get('commit', '?')} on {m.get('cpu', '?')}; gymnasium Walker2d-v5 "
        f"{gym_rate:,.0f} steps/s in the same run (mean of before and after; reference, "
        f"{1e6 / gym_rate:.0f} µs/step); "
        f"episodes per run: "
        + ", ".join(f"{k} {r['frames_per_episode']:.0f} frames each" for k, r in runs.items())
        + ".\n\n"
        + md_table(
            ["policy weights, collector", "part of a collected frame", "µs / frame", "share"], rows
        )
    )
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    out.with_suffix(".json").write_text(json.dumps({"gym_steps_per_s": gym_rate, "runs": runs,
                                                    "machine": m}, indent=2))  # fmt: skip
    print(text)


if __name__ == "__main__":
    main()
