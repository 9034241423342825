"""``SACTrainer`` (``agent=sac``): Soft Actor-Critic on TorchRL's ``SACLoss`` over a history
window, the off-policy learner beside the paper's LSTM-PPO (#36).

The loop reads like the algorithm (Haarnoja et al. 2018, SB3 / CleanRL's defaults): step
``num_envs`` gymnasium envs once (uniform random actions before ``sac.learning_starts``, then the
tanh-Gaussian policy's samples) → store each transition's windows in TorchRL's replay buffer →
``num_envs · sac.utd`` gradient steps of SACLoss (twin Q ensemble batched by SACLoss's vmap,
clipped double-Q soft Bellman target, automatic entropy temperature) with a Polyak target update
(``SoftUpdate``). A log row, the episode rows and the stop check come every ``rollout_len``
vector steps (one "iteration" of ``num_envs · rollout_len`` frames, as PPO's batch).

The state is the last ``sac.history`` agent inputs (:mod:`epistrap.policy.sac_nets`); the fall
penalty (``agent.fall_penalty``) is subtracted at terminations as PPO's is; the logged returns
are the env's own. ``checkpoint.pt`` holds the actor, the loss (Q ensemble, targets, log α), the
optimiser and the RNGs; ``replay.pt`` beside it the replay buffer (written with it), so a resume
continues with the same data; the train log continues its frames column.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDict
from torchrl.data import Bounded, LazyTensorStorage, ReplayBuffer
from torchrl.envs.utils import ExplorationType, set_exploration_type
from torchrl.objectives import SACLoss, SoftUpdate

from epistrap.policy.inputs import input_names
from epistrap.policy.networks import set_torch_threads
from epistrap.policy.normalizers import RunningReturnScaler
from epistrap.policy.sac_nets import SACAgent, build_sac_agent
from epistrap.rl.episodes import EpisodeRecorder
from epistrap.rl.logging import library_chatter_to_file
from epistrap.rl.signals import StopSignals
from epistrap.rl.torchrl_env import vector_env_factory
from epistrap.rl.trainer import PPOTrainer, register_trainer
from epistrap.rl.validate import seed_everything
from epistrap.utils import EpistrapError, atomic_torch_save

REPLAY_FILE = "replay.pt"
#: PPO's columns a SAC row has no value for (train_log.csv keeps every contract column)
_PPO_ONLY = ("loss_objective", "kl_approx", "clip_fraction", "explained_variance")


def validate_sac(a: DictConfig, seed: int) -> None:
    """One-line errors for what this learner does not do or a value it cannot use."""
    s = a.sac
    if seed < 0:
        raise EpistrapError(f"seed={seed}: must be >= 0")
    for key in ("history", "batch_size", "buffer_size"):
        if int(s[key]) < 1:
            raise EpistrapError(f"agent.sac.{key}={s[key]}: must be >= 1")
    for key in ("num_envs", "rollout_len"):
        if int(a[key]) < 1:
            raise EpistrapError(f"agent.{key}={a[key]}: must be >= 1")
    if not 0 < float(s.tau) <= 1:
        raise EpistrapError(f"agent.sac.tau={s.tau}: must be in (0, 1]")
    if float(s.utd) <= 0 or float(a.lr) <= 0:
        raise EpistrapError(f"agent.sac.utd={s.utd}, agent.lr={a.lr}: must be > 0")
    if not 0 < float(a.gamma) < 1:
        raise EpistrapError(f"agent.gamma={a.gamma}: must be in (0, 1)")
    if a.normalize_obs or a.scale_rewards:
        raise EpistrapError(
            "agent=sac reads raw observations and rewards (its replay buffer holds them): "
            "set agent.normalize_obs=false agent.scale_rewards=false"
        )
    if extra := [x for x in input_names(a) if x != "prev_action"]:
        raise EpistrapError(
            f"agent=sac reads the observation and its previous action only, not {extra[0]!r} "
            "(agent.belief_input / belief_teacher / inputs are PPO's, #21)"
        )
    if a.collector not in ("sync",) or a.vector not in ("sync", "async"):
        raise EpistrapError(f"agent=sac steps its envs itself: agent.collector={a.collector!r} "
                            "is PPO's; leave it sync")  # fmt: skip


def replay_state(buffer: ReplayBuffer) -> dict:
    """The filled rows of the buffer in storage order and its writer's position: what a resume
    needs (the storage's own state_dict holds its whole preallocated capacity)."""
    rows = buffer.storage.get(torch.arange(len(buffer))) if len(buffer) else None
    return {"rows": rows, "writer": buffer.writer.state_dict()}


def load_replay(buffer: ReplayBuffer, state: dict) -> None:
    """Refill ``buffer`` (fresh, of the same capacity) from :func:`replay_state`."""
    if state["rows"] is not None:
        if len(state["rows"]) > buffer.storage.max_size:
            raise EpistrapError(
                f"replay.pt holds {len(state['rows'])} rows, agent.sac.buffer_size is "
                f"{buffer.storage.max_size}: resume with the buffer size it was written with"
            )
        buffer.extend(state["rows"])  # rows land at 0..n-1, where they were
    buffer.writer.load_state_dict(state["writer"])


@register_trainer("sac")
class SACTrainer(PPOTrainer):
    """SAC with a history window. Shares PPOTrainer's ``train()`` (signals, checkpoint at the
    end, summary), files and summary; replaces what is algorithm: builders, ``_loop``, state."""

    def __init__(self, cfg: DictConfig, run_dir: Path):  # noqa: D107 - PPO's __init__ is PPO's
        self.cfg, self.a, self.run_dir = cfg, cfg.agent, Path(run_dir)
        library_chatter_to_file(self.run_dir)
        self.seed = int(cfg.seed)
        validate_sac(self.a, self.seed)
        set_torch_threads(self.a.torch_threads)
        seed_everything(self.seed)
        probe = self.env_factory(self.seed, num_envs=1)()
        self.obs_dim = int(probe.single_observation_space.shape[0])
        space = probe.single_action_space
        probe.close()
        self.action_spec = Bounded(low=torch.as_tensor(space.low, dtype=torch.float32),
                                   high=torch.as_tensor(space.high, dtype=torch.float32),
                                   shape=(int(space.shape[0]),))  # fmt: skip
        self.agent: SACAgent = build_sac_agent(self.a, self.obs_dim, self.action_spec)
        self.loss_module = self.make_loss()
        self.target_update = SoftUpdate(self.loss_module, tau=float(self.a.sac.tau))
        self.optim = torch.optim.Adam(self.loss_module.parameters(), lr=float(self.a.lr))
        self.reward_scaler = RunningReturnScaler(self.a.gamma)  # unused (raw rewards); resumable
        self.generator = torch.Generator().manual_seed(self.seed)
        self.frames, self.log_rows = 0, []
        self.episodes = EpisodeRecorder(cfg, self.a.num_envs)
        self.frames_per_batch = int(self.a.num_envs * self.a.rollout_len)
        self.total_iters = max(1, -(-int(self.a.total_frames) // self.frames_per_batch))
        self.buffer = self.make_buffer()
        self.fused_loss, self.smooth_coeff, self.decoupled = None, 0.0, False

    # ------------------------------------------------------------------ builders
    def env_factory(self, seed: int, num_envs: int | None = None):
        randomize = None if self.cfg.get("randomize") is None else (self.cfg.randomize, seed)
        a = self.a if num_envs is None else OmegaConf.merge(self.a, {"num_envs": num_envs})
        return vector_env_factory(self.cfg.env, self.cfg.stressor, a, randomize=randomize)

    def make_loss(self) -> SACLoss:
        """TorchRL's SACLoss (v2: no separate V network), twin Q networks, target entropy
        −act_dim, γ = agent.gamma; the Bellman target is clipped double-Q's
        r + γ (1 − terminated) (min_j Q'_j(s', a') − α log π(a'|s')), the critic loss
        Σ_j mean (Q_j − y)² (SB3 halves it)."""
        loss = SACLoss(self.agent.head, self.agent.qvalue, num_qvalue_nets=2,
                       alpha_init=float(self.a.sac.alpha_init), action_spec=self.action_spec,
                       delay_qvalue=True, target_entropy="auto",
                       loss_function="l2")  # fmt: skip
        loss.make_value_estimator(gamma=float(self.a.gamma))
        return loss

    def make_buffer(self) -> ReplayBuffer:
        return ReplayBuffer(storage=LazyTensorStorage(int(self.a.sac.buffer_size)),
                            batch_size=int(self.a.sac.batch_size))  # fmt: skip

    def parameters(self) -> list[torch.nn.Parameter]:
        return list(self.loss_module.parameters())

    # ------------------------------------------------------------------ state
    def state_dict(self) -> dict[str, Any]:
        """PPO's checkpoint keys, with ``critic`` = the loss (Q ensemble, targets, log α)."""
        self.agent.critic = self.loss_module  # what CheckpointMixin saves as the critic
        return super().state_dict()

    def load_state_dict(self, state: dict[str, Any], source: str = "checkpoint") -> None:
        self.agent.critic = self.loss_module
        super().load_state_dict(state, source=source)
        replay = Path(source).expanduser().parent / REPLAY_FILE
        if replay.is_file():  # written with the checkpoint: the data the run had at its frames
            load_replay(self.buffer, torch.load(replay, weights_only=False))

    def save(self, path: Path) -> None:
        super().save(path)
        atomic_torch_save(replay_state(self.buffer), Path(path).parent / REPLAY_FILE)

    # ------------------------------------------------------------------ algorithm
    def update(self, n_steps: int) -> dict[str, float]:
        """``n_steps`` SACLoss gradient steps on replay samples; their mean losses, α, entropy."""
        sums: dict[str, float] = {}
        for _ in range(n_steps):
            out = self.loss_module(self.buffer.sample())
            loss = out["loss_actor"] + out["loss_qvalue"] + out["loss_alpha"]
            self.optim.zero_grad(set_to_none=True)
            loss.backward()
            self.optim.step()
            self.target_update.step()
            for k in ("loss_actor", "loss_qvalue", "loss_alpha", "alpha", "entropy"):
                sums[k] = sums.get(k, 0.0) + float(out[k].detach())
        return {k: v / max(n_steps, 1) for k, v in sums.items()}

    def act(self, window: torch.Tensor) -> torch.Tensor:
        """Uniform random actions before ``sac.learning_starts``, then the policy's samples."""
        if self.frames < int(self.a.sac.learning_starts):
            low, high = self.action_spec.space.low, self.action_spec.space.high
            u = torch.rand(window.shape[0], low.shape[-1], generator=self.generator)
            return low + (high - low) * u
        with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
            return self.agent.head(TensorDict(observation=window, batch_size=[len(window)]))[
                "action"
            ]

    def _loop(self, remaining: int, logger, bar, t_start: float, stop: StopSignals) -> None:
        from epistrap.rl.sac_rollout import WindowedEnvs

        interval = int(self.a.checkpoint_interval) or 10**18
        next_ckpt = self.frames + interval
        envs = WindowedEnvs(self, seed=self.seed + self.frames)
        try:
            while self.frames < self.total_iters * self.frames_per_batch:
                row = envs.iteration(t_start)
                r = row["episode_return_mean"]
                ret = "n/a" if r != r else f"{r:.0f}"
                next_ckpt = self.after_iteration(row, logger, bar, self.frames_per_batch, ret,
                                                 next_ckpt)  # fmt: skip
                if stop.signum:
                    break
        finally:
            envs.close()

    def log_row(self, it: int, stats: dict, metrics: dict, t0: float, t_upd: float,
                t_start: float) -> dict:  # fmt: skip
        """One train_log row; PPO's columns this learner has no value for are NaN."""
        now, nan = time.perf_counter(), float("nan")
        ret, length = stats["returns"], stats["lengths"]
        row = {
            "frames": self.frames, "iteration": it,
            "episode_return_mean": float(np.mean(ret)) if ret else nan,
            "episode_length_mean": float(np.mean(length)) if length else nan,
            "episodes": len(ret), **dict.fromkeys(_PPO_ONLY, nan),
            "loss_critic": metrics.get("loss_qvalue", nan), **metrics,
            "lr": self.optim.param_groups[0]["lr"], "fps": self.frames_per_batch / (now - t0),
            "collect_s": (now - t0) - t_upd, "update_s": t_upd, "wall_s": now - t_start,
            "replay_size": len(self.buffer),
        }  # fmt: skip
        row.setdefault("entropy", nan)
        self.log_rows.append(row)
        return row
