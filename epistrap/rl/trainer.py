"""``PPOTrainer``: (recurrent) PPO on a stressed MuJoCo env with TorchRL 0.14, made to be extended.

The loop reads like the algorithm — collect N envs x T steps -> ``process_batch`` (reward
scaling; variants shape rewards here) -> GAE (shifted, over the recurrent critic) -> E epochs of
ClipPPOLoss (+ ``extra_losses``) over minibatches of sequences -> ``on_iteration_end``. A variant
subclasses and overrides hooks, never the loop; ``@register_trainer("name")`` plus
``agent.trainer=name`` selects it from the command line. ``state_dict()`` holds everything a
resume needs (variants add their own keys through ``super().state_dict()``).

Files in ``run_dir``: ``checkpoint.pt`` (interval + end, atomic), ``train_log.csv`` (one row
per batch, columns :data:`epistrap.contracts.TRAIN_LOG_COLUMNS` plus any a hook adds),
``summary.json``.
"""

from __future__ import annotations

import json
import signal
import time
from collections.abc import Iterator
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDictBase
from torchrl.collectors import Collector
from torchrl.modules import set_recurrent_mode
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE

from epistrap.policy.networks import Agent, build_agent, feature_width, set_torch_threads
from epistrap.policy.normalizers import RunningReturnScaler
from epistrap.rl.episodes import EpisodeRecorder
from epistrap.rl.fused import FusedPolicy, FusedPPOLoss
from epistrap.rl.lean_collector import LeanCollector
from epistrap.rl.logging import library_chatter_to_file, make_logger
from epistrap.rl.registry import TRAINERS, register_trainer, trainer_class
from epistrap.rl.run_summary import run_summary
from epistrap.rl.signals import StopSignals, TrainingInterrupted, worker_env
from epistrap.rl.smoothness import minibatch_loc, temporal_smoothness
from epistrap.rl.torchrl_env import (
    TRAINER_INFO_KEYS,
    env_factory,
    make_train_env,
    vector_env_factory,
)
from epistrap.rl.trainer_state import CheckpointMixin
from epistrap.rl.validate import seed_everything, validate_agent
from epistrap.utils import EpistrapError, atomic_write_csv, atomic_write_text
from epistrap.utils.progress import progress_bar

__all__ = ["LOSS_METRICS", "PPOTrainer", "TRAINERS", "register_trainer", "trainer_class"]

#: ClipPPOLoss outputs averaged over minibatches into each train_log row
LOSS_METRICS = ("loss_objective", "loss_critic", "kl_approx", "clip_fraction", "explained_variance")


@register_trainer("ppo")
class PPOTrainer(CheckpointMixin):
    """Base case: LSTM-PPO (``agent=lstm_ppo``) and its MLP ablation (``agent=mlp_ppo``)."""

    #: the loss standardises each minibatch's advantages; a variant that standardises its own
    #: (MaxInfo-PPO's reward and cost advantages, before mixing them) sets False
    normalize_advantage: bool = True

    #: True: the env pipeline adds the trainer-only risk cost (``next/cost``, ``next/nominal``)
    uses_risk_cost = False

    def __init__(self, cfg: DictConfig, run_dir: Path):
        self.cfg, self.a, self.run_dir = cfg, cfg.agent, Path(run_dir)
        library_chatter_to_file(self.run_dir)
        self.seed = int(cfg.seed)
        validate_agent(self.a, self.seed)
        set_torch_threads(self.a.torch_threads)
        seed_everything(self.seed)
        probe = make_train_env(
            cfg.env,
            cfg.stressor,
            OmegaConf.merge(self.a, {"num_envs": 1}),
            randomize=None if cfg.get("randomize") is None else (cfg.randomize, self.seed),
            risk=self.uses_risk_cost,
        )
        self.obs_dim = int(probe.observation_spec["observation"].shape[-1])
        self.action_spec = probe.action_spec
        probe.close()
        self.agent: Agent = self.make_agent()
        self.adv_module = GAE(
            gamma=self.a.gamma,
            lmbda=self.a.lmbda,
            value_network=self.agent.critic,
            shifted=True,
            average_gae=False,
        )
        self.loss_module = self.make_loss()
        self.fused_loss = self.make_fused_loss()
        self.smooth_coeff = float(self.a.get("smooth_coeff", 0.0))
        #: agent.lag_correction=decoupled (validate_agent allows none | decoupled)
        self.decoupled = self.a.get("lag_correction", "none") == "decoupled"
        if self.fused_loss is not None:
            self.fused_loss.keep_loc = self.smooth_coeff > 0
        elif self.decoupled:
            raise EpistrapError(
                f"agent.lag_correction=decoupled: trainer {self.a.trainer!r} "
                "brings its own loss (the decoupled objective is FusedPPOLoss's)"
            )
        self.optim = self.make_optimizer()
        self.reward_scaler = RunningReturnScaler(self.a.gamma)
        self.generator = torch.Generator().manual_seed(self.seed)
        self.frames, self.log_rows = 0, []
        self.episodes = EpisodeRecorder(cfg, self.a.num_envs)
        self.frames_per_batch = int(self.a.num_envs * self.a.rollout_len)
        self.total_iters = max(1, -(-int(self.a.total_frames) // self.frames_per_batch))

    # ------------------------------------------------------------------ builders
    def make_agent(self) -> Agent:
        agent = build_agent(self.a, self.obs_dim, self.action_spec)
        if self.a.get("zero_features", False):  # a resume loads its own weights over these
            from epistrap.policy.widen import zero_feature_inputs

            zero_feature_inputs([agent.actor, agent.critic], self.obs_dim, feature_width(self.a))
        return agent

    def make_loss(self) -> ClipPPOLoss:
        a = self.a
        return ClipPPOLoss(
            self.agent.actor,
            self.agent.critic,
            clip_epsilon=a.clip_epsilon,
            entropy_bonus=a.entropy_coeff > 0,
            entropy_coeff=a.entropy_coeff,
            critic_coeff=a.critic_coeff,
            loss_critic_type="l2",
            normalize_advantage=self.normalize_advantage,
        )

    def make_fused_loss(self) -> FusedPPOLoss | None:
        """The loss the update runs (``agent.impl=fused``, same numbers as ``loss_module``);
        None = run ``loss_module`` itself (also for a variant that overrides ``make_loss``)."""
        a = self.a
        if (
            a.get("impl", "fused") != "fused"
            or type(self).make_loss is not PPOTrainer.make_loss
            or self.agent.loc_net is None
        ):  # a custom loss, or an agent built without the plain pieces
            return None
        return FusedPPOLoss(self.agent, a.clip_epsilon, a.critic_coeff, a.entropy_coeff,
                            normalize_advantage=self.normalize_advantage)  # fmt: skip

    def parameters(self) -> list[torch.nn.Parameter]:
        """What the optimiser trains (and gradient clipping covers); variants append theirs
        (modules they build in ``make_agent``/``make_loss``, which run before the optimiser)."""
        return list(self.loss_module.parameters())

    def make_optimizer(self) -> torch.optim.Optimizer:
        return torch.optim.Adam(self.parameters(), lr=self.a.lr, eps=1e-5, fused=True)

    def make_collector(self, remaining: int) -> Collector:
        # each (re)start seeds the envs from (seed, frames), so a resumed run is reproducible too
        seed = self.seed + self.frames
        randomize = None if self.cfg.get("randomize") is None else (self.cfg.randomize, seed)
        self.episodes.start(seed)
        if self.a.collector in ("lean", "lean_sync"):
            return self.make_lean_collector(remaining, seed, randomize)
        make = env_factory(
            self.cfg.env,
            self.cfg.stressor,
            self.a,
            self.agent.primers(),
            seed=seed,
            randomize=randomize,
            risk=self.uses_risk_cost,
        )
        kw = dict(
            frames_per_batch=self.frames_per_batch, total_frames=remaining, device=self.a.device
        )
        policy = self.agent.policy if self.fused_loss is None else FusedPolicy(self.agent)
        if self.a.collector == "async":
            worker_make = partial(worker_env, make, self.run_dir)  # signals stay ours
            return Collector(worker_make, policy, num_collectors=1, sync=False, **kw)
        return Collector(make(), policy, **kw)

    def make_lean_collector(self, remaining: int, seed: int, randomize) -> LeanCollector:
        """``agent.collector=lean`` (a worker) / ``lean_sync``: the fused policy on the gymnasium
        vector env itself (agents/lean_collector.py); trainers on the fused loss and policy."""
        if self.fused_loss is None:  # the memory and agent.impl are checked by validate_agent
            raise EpistrapError(
                f"agent.collector={self.a.collector}: trainer {self.a.get('trainer') or 'ppo'!r} "
                "brings its own loss or policy; use sync or async"
            )
        make = vector_env_factory(
            self.cfg.env, self.cfg.stressor, self.a, randomize=randomize, **self.signal_options()
        )
        return LeanCollector(
            make, self.agent, obs_dim=self.obs_dim, act_dim=int(self.action_spec.shape[-1]),
            num_envs=int(self.a.num_envs), rollout_len=int(self.a.rollout_len),
            total_frames=remaining, seed=seed, worker=self.a.collector == "lean",
            run_dir=self.run_dir, env_processes=self.a.vector == "async",
            info_keys=self.signal_keys(),
        )  # fmt: skip

    def signal_options(self) -> dict[str, Any]:
        """The trainer-only signals the lean collector's envs add to their info
        (:func:`~epistrap.rl.torchrl_env.vector_env_factory`'s keywords); variants add theirs."""
        return {"risk": self.uses_risk_cost}

    def signal_keys(self) -> tuple[str, ...]:
        """The info keys those signals land under, read into ``("next", key)`` of each batch."""
        return TRAINER_INFO_KEYS if self.uses_risk_cost else ()

    # --------------------------------------------------------------------- hooks
    def process_batch(self, batch: TensorDictBase) -> TensorDictBase:
        """Before GAE. Default: ``agent.fall_penalty`` (subtracted at every termination: a fall,
        never a time-limit truncation; 0 = off), then rewards scaled by the running std of the
        discounted return. The logs keep the env's own returns (recorded before this)."""
        penalty = float(self.a.get("fall_penalty", 0.0))
        if penalty > 0:
            batch["next", "reward"] = batch["next", "reward"] - penalty * batch[
                "next", "terminated"
            ].to(batch["next", "reward"].dtype)
        if self.a.scale_rewards:
            batch["next", "reward"] = self.reward_scaler(
                batch["next", "reward"], batch["next", "done"]
            )
        return batch

    def extra_losses(
        self, minibatch: TensorDictBase, loss_td: TensorDictBase
    ) -> dict[str, torch.Tensor]:
        """Terms added to the PPO loss of each minibatch (``{name: scalar}``; each is logged as
        ``loss_<name>``). Default: none."""
        return {}

    def on_iteration_end(self, batch: TensorDictBase, row: dict[str, Any]) -> None:
        """After the update and weight sync; add columns to ``row`` (this batch's log row)."""

    # ---------------------------------------------------------------- algorithm
    def items(self, batch: TensorDictBase) -> TensorDictBase:
        """The batch as sequences of seq_len steps (recurrent) or single steps. Items hold each
        step's own entries: ``next`` (already consumed by GAE) is left out."""
        batch = batch.exclude("next", "collector")
        if not self.a.recurrent:
            return batch.reshape(-1)
        n, t = batch.shape
        return batch.reshape(n, t // self.a.seq_len, self.a.seq_len).reshape(-1, self.a.seq_len)

    def minibatches(self, batch: TensorDictBase) -> Iterator[TensorDictBase]:
        """:meth:`items` shuffled into num_minibatches."""
        items = self.items(batch)
        perm = torch.randperm(items.shape[0], generator=self.generator)
        shuffled, start = items[perm], 0  # one gather per epoch; minibatches are slices of it
        for idx in perm.chunk(int(self.a.num_minibatches)):
            yield shuffled[start : start + idx.numel()]
            start += idx.numel()

    def estimate_advantages(self, batch: TensorDictBase) -> None:
        """Writes ``advantage`` / ``value_target`` into the batch. Default: shifted GAE over the
        (recurrent) critic; variants add their own (e.g. a cost critic's)."""
        with torch.no_grad(), set_recurrent_mode(True):
            self.adv_module(batch)

    def update(self, batch: TensorDictBase) -> dict[str, float]:
        """GAE over the whole batch, then E epochs of minibatch PPO steps; mean loss metrics, plus
        the first minibatch's KL and clip fraction (``kl_lag``, ``clip_fraction_lag``)."""
        self.estimate_advantages(batch)
        if self.decoupled:  # π_prox: the policy at this update's start
            batch.set(
                "prox_log_prob", self.fused_loss.log_prob(self.items(batch)).reshape(batch.shape)
            )
        params, values = self.parameters(), {}
        for _ in range(int(self.a.epochs)):
            for mb in self.minibatches(batch):
                with set_recurrent_mode(True):
                    lv = (self.loss_module if self.fused_loss is None else self.fused_loss)(mb)
                loss = (
                    lv["loss_objective"]
                    + lv["loss_critic"]
                    + lv.get("loss_entropy", torch.zeros(()))
                )
                terms = {f"loss_{k}": v for k, v in self.extra_losses(mb, lv).items()}
                if (
                    self.smooth_coeff > 0
                ):  # CAPS's temporal term, for every trainer (agents/smoothness.py)
                    terms["loss_smooth"] = self.smooth_coeff * temporal_smoothness(
                        minibatch_loc(self.agent, mb, lv), mb["is_init"]
                    )
                for v in terms.values():
                    loss = loss + v
                self.optim.zero_grad(set_to_none=True)
                loss.backward()
                torch.nn.utils.clip_grad_norm_(params, self.a.max_grad_norm, foreach=True)
                self.optim.step()
                for k, v in [*((k, lv.get(k, None)) for k in LOSS_METRICS), *terms.items()]:
                    if v is not None:
                        values.setdefault(k, []).append(v.detach().float().mean())
        out = {k: float(torch.stack(v).mean()) for k, v in values.items()}
        # policy lag: the first minibatch is scored before any step on this batch, so its KL is
        # the behaviour policy's distance from the one being updated (0 with collector=sync)
        for k in ("kl_approx", "clip_fraction"):
            if values.get(k):
                out[k.replace("_approx", "") + "_lag"] = float(values[k][0])
        return out

    def train(self) -> dict:
        """Collect -> update until ``agent.total_frames``; checkpoint every
        ``agent.checkpoint_interval``. A SIGTERM / SIGINT (SLURM preemption, ``timeout``,
        Ctrl-C) stops after the current batch: the checkpoint and logs are written at it,
        summary.json says ``interrupted``, and :class:`TrainingInterrupted` is raised."""
        self.run_dir.mkdir(parents=True, exist_ok=True)
        start_frames = self.frames
        remaining = max(0, self.total_iters * self.frames_per_batch - self.frames)
        logger = make_logger(self.cfg.logger, self.run_dir)
        t_session = time.perf_counter()
        # a resumed run's wall_s goes on from its checkpoint's last row, as frames does: the
        # log reads as one run's (its lineage's) training wall-clock
        t_start = t_session - (float(self.log_rows[-1]["wall_s"]) if self.log_rows else 0.0)
        bar = progress_bar(total=self.total_iters * self.frames_per_batch, initial=self.frames,
                           unit="f", disable=not self.cfg.progress, dynamic_ncols=True)  # fmt: skip
        with StopSignals() as stop:
            if remaining > 0:
                self._loop(remaining, logger, bar, t_start, stop)
            bar.close()
            self.save(self.run_dir / "checkpoint.pt")
            self.write_log()
            summary = self.summary(time.perf_counter() - t_session, start_frames)
            if stop.signum:
                summary.update(status="interrupted", signal=signal.Signals(stop.signum).name)
            atomic_write_text(self.run_dir / "summary.json", json.dumps(summary, indent=2))
            logger.close()
        if stop.signum:
            raise TrainingInterrupted(stop.signum, self.frames, self.run_dir / "checkpoint.pt")
        return summary

    def _loop(self, remaining: int, logger, bar, t_start: float, stop: StopSignals) -> None:
        interval = int(self.a.checkpoint_interval) or 10**18
        next_ckpt = self.frames + interval
        recent = [r["episode_return_mean"] for r in self.log_rows[-1:]
                  if r["episode_return_mean"] == r["episode_return_mean"]]  # fmt: skip
        collector = self.make_collector(remaining)
        try:
            t_batch = time.perf_counter()
            for batch in collector:
                row, returns = self._iteration(collector, batch, t_batch, t_start)
                recent = returns or recent
                t_batch = t_start + row["wall_s"]
                ret = f"{np.mean(recent):.0f}" if recent else "n/a"
                next_ckpt = self.after_iteration(row, logger, bar, batch.numel(), ret, next_ckpt)
                if stop.signum:
                    break
        finally:
            collector.shutdown()

    def after_iteration(self, row: dict, logger, bar, frames: int, ret: str, next_ckpt: int) -> int:
        """Log the row, advance the bar, checkpoint when due; the next checkpoint's frames
        (every trainer's loop ends its iteration here)."""
        if row["iteration"] % self.cfg.logger.log_interval == 0:
            logger.log(row, self.frames)
            self.write_log()
        bar.update(frames)
        bar.set_postfix(fps=f"{row['fps']:.0f}", ret=ret, refresh=False)
        if self.frames >= next_ckpt:
            self.save(self.run_dir / "checkpoint.pt")
            self.keep_snapshot()
            next_ckpt += int(self.a.checkpoint_interval) or 10**18
        return next_ckpt

    def _iteration(self, collector, batch, t_batch: float, t_start: float) -> tuple[dict, list]:
        """One collector batch: GAE + PPO update; its train_log row and finished returns."""
        it = self.frames // self.frames_per_batch
        if self.a.anneal_lr:
            for g in self.optim.param_groups:
                g["lr"] = self.a.lr * (1.0 - it / self.total_iters)
        done = batch["next", "done"]
        ep_ret = batch["next", "episode_reward"][done]
        ep_len = batch["next", "step_count"][done].float()
        # entropy of the behaviour policy, Monte Carlo
        entropy = -float(batch[self.loss_module.tensor_keys.sample_log_prob].mean())
        self.episodes.record(batch, self.frames)
        batch = self.process_batch(batch)
        t_update = time.perf_counter()
        metrics = self.update(batch)
        if self.a.normalize_obs:  # after the update: this batch was scored with its own stats
            self.agent.obs_norm.update(batch["observation"])
        collector.update_policy_weights_()
        self.frames += batch.numel()
        now, nan = time.perf_counter(), float("nan")
        row = {
            "frames": self.frames,
            "iteration": it + 1,
            "episode_return_mean": float(ep_ret.mean()) if ep_ret.numel() else nan,
            "episode_length_mean": float(ep_len.mean()) if ep_len.numel() else nan,
            "episodes": int(ep_ret.numel()),
            **metrics,
            "entropy": entropy,
            "lr": self.optim.param_groups[0]["lr"],
            "fps": self.frames_per_batch / (now - t_batch),
            "collect_s": t_update - t_batch,
            "update_s": now - t_update,
            "wall_s": now - t_start,
        }
        if hasattr(collector, "collect_s"):  # the lean collectors: its own seconds for the batch
            row["collector_s"] = float(collector.collect_s)  # (the worker's, beside the update)
        self.on_iteration_end(batch, row)
        self.log_rows.append(row)
        return row, ep_ret.tolist()

    # ------------------------------------------------------------------- files
    def write_log(self) -> None:
        atomic_write_csv(pd.DataFrame(self.log_rows), self.run_dir / "train_log.csv")

    def write_episodes(self) -> None:
        """train_episodes.csv (rewritten at checkpoints and at the end, not every batch)."""
        self.episodes.write(self.run_dir)

    def summary(self, wall: float, start_frames: int) -> dict:
        return run_summary(self, wall, start_frames)
