"""``train_episodes.csv``: one row per finished training episode with the stressor it ran under.

With ``+randomize`` the stressor of env i's k-th episode is ``StressorSampler.sample(i, k)``, the
same pure function the env drew it from (:mod:`epistrap.envs.randomize`), so the trainer only
counts finished episodes per env. With a fixed ``+stressor`` every episode carries its halves.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd
import torch

from epistrap.envs import condition_halves, describe_half
from epistrap.utils import atomic_write_csv, read_run_csv
from epistrap.utils.config import get

COLUMNS = [
    "frames",
    "env",
    "episode",
    "condition",
    "observation_stressor",
    "dynamics_stressor",
    "onset",
    "return",
    "length",
    "sampler_seed",
]


class EpisodeRecorder:
    def __init__(self, cfg: Any, num_envs: int):
        self.cfg, self.num_envs = cfg, int(num_envs)
        self.rows: list[dict[str, Any]] = []
        self.sampler, self.counts, self.sampler_seed = None, [0] * self.num_envs, 0

    def start(self, sampler_seed: int) -> None:
        """A new collector: fresh envs, episode counters from 0, draws from ``sampler_seed``
        (recorded per row: (sampler_seed, env, episode) is unique across resumes and names the
        draw)."""
        self.sampler_seed = int(sampler_seed)
        if self.cfg.get("randomize") is not None:
            from epistrap.envs.randomize import StressorSampler

            self.sampler = StressorSampler(self.cfg.randomize, self.cfg.env, sampler_seed)
        self.counts = [0] * self.num_envs

    def _stressor(self, env: int) -> dict[str, Any]:
        if self.sampler is not None:
            return self.sampler.sample(env, self.counts[env])
        st = self.cfg.stressor
        if st is None:
            return {"condition": "C1", "onset": 0, "observation": [], "dynamics": []}
        return {
            "condition": st.condition,
            "onset": int(st.onset),
            "observation": st.observation,
            "dynamics": st.dynamics,
        }

    def record(self, batch, frames_before: int) -> None:
        """Rows for every episode that ended in ``batch`` ([envs, time]), in time order."""
        done = batch["next", "done"].squeeze(-1)
        ret, length = (
            batch["next", "episode_reward"].squeeze(-1),
            batch["next", "step_count"].squeeze(-1),
        )
        for t, i in sorted((int(t), int(i)) for i, t in torch.nonzero(done).tolist()):
            st = self._stressor(i)
            obs_on, dyn_on = condition_halves(st["condition"])
            self.rows.append(
                {
                    "frames": frames_before + (t + 1) * self.num_envs,
                    "env": i,
                    "episode": self.counts[i],
                    "condition": st["condition"],
                    "observation_stressor": describe_half(
                        get(st, "observation") if obs_on else [], self.cfg.env
                    ),
                    "dynamics_stressor": describe_half(
                        get(st, "dynamics") if dyn_on else [], self.cfg.env
                    ),
                    "onset": int(st["onset"]),
                    "return": float(ret[i, t]),
                    "length": int(length[i, t]),
                    "sampler_seed": self.sampler_seed,
                }
            )
            self.counts[i] += 1

    def carry_from(self, resume_path: str, frames: int) -> None:
        """On resume: the rows the checkpoint's run wrote up to its frame count (if its file is
        there; shipped agents and kept results have it gzipped)."""
        try:
            df = read_run_csv(Path(resume_path).expanduser().parent, "train_episodes.csv")
        except FileNotFoundError:
            return
        self.rows = df[df.frames <= frames].to_dict("records")

    def write(self, run_dir: Path) -> None:
        atomic_write_csv(
            pd.DataFrame(self.rows, columns=COLUMNS), Path(run_dir) / "train_episodes.csv"
        )
