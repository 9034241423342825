"""The envs of :class:`~epistrap.rl.sac.SACTrainer`: a gymnasium vector env stepped once
per call, each env's history window carried across steps (zeros before an episode's first
step, as :class:`~epistrap.policy.sac_nets.WindowMemory` starts), every transition written to
the replay buffer, and the gradient steps interleaved (``num_envs · sac.utd`` per vector step).

Autoreset is gymnasium's SAME_STEP: a finished env returns its reset observation and the final
one in ``info["final_obs"]``, so the stored next window ends with the true last observation and
the next step's window starts afresh.
"""

from __future__ import annotations

import time

import numpy as np
import torch
from tensordict import TensorDict


class WindowedEnvs:
    def __init__(self, trainer, seed: int):
        self.t, a = trainer, trainer.a
        self.n, self.history, self.d = int(a.num_envs), int(a.sac.history), trainer.obs_dim
        self.penalty = float(a.get("fall_penalty", 0.0))
        trainer.episodes.start(seed)  # as PPO's collector: env draws from (seed, frames)
        self.venv = trainer.env_factory(seed)()
        obs, _ = self.venv.reset(seed=int(seed))
        self.prev = torch.zeros(self.n, self.history - 1, self.d)  # the window before this obs
        self.obs = torch.as_tensor(obs, dtype=torch.float32)
        self.ret, self.len = np.zeros(self.n), np.zeros(self.n, dtype=int)

    def window(self, x: torch.Tensor, prev: torch.Tensor) -> torch.Tensor:
        return torch.cat([prev, x.unsqueeze(1)], 1).reshape(len(x), -1)

    def step(self, stats: dict) -> torch.Tensor:
        """One vector step: act, store the transitions; returns this step's done flags."""
        win = self.window(self.obs, self.prev)
        action = self.t.act(win)
        nxt, reward, term, trunc, info = self.venv.step(action.numpy())
        done = np.logical_or(term, trunc)
        final = np.array(nxt, dtype=np.float32, copy=True)
        for i in np.flatnonzero(done):
            final[i] = info["final_obs"][i]
        final_t = torch.as_tensor(final)
        full = torch.cat([self.prev, self.obs.unsqueeze(1)], 1)  # [N, history, d]
        next_win = self.window(final_t, full[:, 1:])
        r = torch.as_tensor(reward, dtype=torch.float32) - self.penalty * torch.as_tensor(term)
        self.t.buffer.extend(TensorDict({
            "observation": win, "action": action,
            "next": {"observation": next_win, "reward": r.unsqueeze(-1),
                     "done": torch.as_tensor(done).unsqueeze(-1),
                     "terminated": torch.as_tensor(term).unsqueeze(-1)},
        }, batch_size=[self.n]))  # fmt: skip
        self.ret += reward
        self.len += 1
        for i in np.flatnonzero(done):
            stats["returns"].append(float(self.ret[i]))
            stats["lengths"].append(int(self.len[i]))
        # per step, before the reset below: a done step holds its episode's total
        stats["episode_reward"].append(torch.as_tensor(self.ret, dtype=torch.float32).clone())
        stats["step_count"].append(torch.as_tensor(self.len).clone())
        self.ret[done], self.len[done] = 0.0, 0
        self.prev = full[:, 1:].clone()
        self.prev[torch.as_tensor(done)] = 0.0  # a new episode's window starts empty
        self.obs = torch.as_tensor(nxt, dtype=torch.float32)
        return torch.as_tensor(done)

    def iteration(self, t_start: float) -> dict:
        """``rollout_len`` vector steps with their gradient steps; the iteration's log row."""
        t, a = self.t, self.t.a
        t0, t_upd, metrics, steps = time.perf_counter(), 0.0, {}, 0
        stats = {"returns": [], "lengths": [], "episode_reward": [], "step_count": []}
        dones = []
        n_updates = max(1, round(self.n * float(a.sac.utd)))
        frames_before = t.frames
        for _ in range(int(a.rollout_len)):
            dones.append(self.step(stats))
            t.frames += self.n
            if t.frames >= int(a.sac.learning_starts) and len(t.buffer) >= int(a.sac.batch_size):
                u0 = time.perf_counter()
                m = t.update(n_updates)
                t_upd += time.perf_counter() - u0
                steps += 1
                for k, v in m.items():
                    metrics[k] = metrics.get(k, 0.0) + v
        metrics = {k: v / steps for k, v in metrics.items()}
        # train_episodes.csv reads PPO's batch layout: [envs, time] done / return / length
        batch = TensorDict({"next": {
            "done": torch.stack(dones, 1).unsqueeze(-1),
            "episode_reward": torch.stack(stats["episode_reward"], 1).unsqueeze(-1),
            "step_count": torch.stack(stats["step_count"], 1).unsqueeze(-1),
        }}, batch_size=[self.n, len(dones)])  # fmt: skip
        t.episodes.record(batch, frames_before)
        it = t.frames // t.frames_per_batch
        return t.log_row(it, stats, metrics, t0, t_upd, t_start)

    def close(self) -> None:
        self.venv.close()
