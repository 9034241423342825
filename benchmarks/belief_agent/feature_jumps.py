"""How far the true θ's feature columns move in a policy's *normalised* input when a shift
switches on (issue #21: why a teacher trained from scratch collapses off nominal).

    python benchmarks/belief_agent/feature_jumps.py CHECKPOINT [OBS:DYN ...]

For each stressor (default: mask3:mass1_5 mask1:gear0_6 noise0_1:friction0_5) it steps C1, C2
and C3 envs past the onset, writes the teacher's features (epistrap/belief/teacher.py) and
normalises them with the checkpoint's running observation statistics (the ±10 clip included),
then prints the largest |z| and how many columns exceed 5. A policy trained with
agent.norm_features=false reads these columns raw; the figures say what it would see otherwise.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from epistrap.api import EnvBatch, TeacherFeatures, compose_config, load_checkpoint

DEFAULT = ["mask3:mass1_5", "mask1:gear0_6", "noise0_1:friction0_5"]


def jumps(ckpt_path: str, stressors: list[str], obs_dim: int = 17, act_dim: int = 6) -> list:
    actor = load_checkpoint(ckpt_path)["actor"]
    key = next(k for k in actor if k.endswith("obs_norm.mean") or k.endswith("module.mean"))
    mean = actor[key].numpy()[obs_dim + act_dim :]
    var = actor[key.replace("mean", "var")].numpy()[obs_dim + act_dim :]
    teacher, rows = TeacherFeatures("walker2d"), []
    for item in stressors:
        obs, dyn = item.split(":")
        overrides = ["+stressor=combined", f"+observation={obs}", f"+dynamics={dyn}",
                     "stressor.onset=2", "episodes=1"]  # fmt: skip
        cfg = compose_config("evaluate", overrides)
        batch = EnvBatch(cfg, ["C1", "C2", "C3"], 1)
        o = batch.reset()
        for _ in range(4):
            batch.step(o, np.zeros((3, act_dim)))
        privileged, first = batch.privileged_inputs()
        for i, cond in enumerate(("C1", "C2", "C3")):
            z = np.clip((teacher(privileged[i], bool(first[i])) - mean) / np.sqrt(var + 1e-8),
                        -10, 10)  # fmt: skip
            rows.append((item, cond, float(np.abs(z).max()), int((np.abs(z) > 5).sum())))
    return rows


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    ap.add_argument("checkpoint")
    ap.add_argument("stressors", nargs="*", default=DEFAULT)
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    print("| stressor | cond | max abs z | columns above 5 |\n|---|---|---|---|")
    for item, cond, zmax, n in jumps(args.checkpoint, args.stressors):
        print(f"| {item} | {cond} | {zmax:.1f} | {n} |")


if __name__ == "__main__":
    main()
