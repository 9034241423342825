"""`epistrap train`: (LSTM-)PPO on a stressed MuJoCo env with TorchRL 0.14.

Reads top to bottom like the algorithm: collect N envs x T steps -> scale rewards -> GAE
(shifted, over the LSTM critic) -> E epochs of ClipPPOLoss over minibatches of sequences.
Writes ``checkpoint.pt`` (interval + end, atomic), ``train_log.csv`` and ``summary.json`` into
the Hydra run dir; ``resume=PATH`` continues from a checkpoint's frame count.
"""

from __future__ import annotations

import json
import random
import time
from pathlib import Path

import numpy as np
import pandas as pd
import torch
from omegaconf import DictConfig, OmegaConf
from torchrl.modules import set_recurrent_mode
from torchrl.collectors import Collector
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE
from tqdm.auto import tqdm

from epistrap.agents.checkpoint import load_checkpoint, save_checkpoint
from epistrap.agents.logging import make_logger
from epistrap.agents.lstm_ppo import RunningReturnScaler, build_agent, set_torch_threads
from epistrap.agents.torchrl_env import env_factory, make_train_env
from epistrap.envs import half_names, validate_stressor
from epistrap.utils import EpistrapError, atomic_write_csv, atomic_write_text


def validate_agent(a: DictConfig, seed: int = 0) -> None:
    if seed < 0:
        raise EpistrapError(f"seed={seed}: must be >= 0")
    for key in ("total_frames", "num_envs", "rollout_len", "epochs", "num_minibatches", "seq_len"):
        if int(a[key]) < 1:
            raise EpistrapError(f"agent.{key}={a[key]}: must be >= 1")
    if a.recurrent and a.rollout_len % a.seq_len:
        raise EpistrapError(f"agent.seq_len={a.seq_len}: must divide agent.rollout_len={a.rollout_len}")
    n_items = a.num_envs * (a.rollout_len // a.seq_len if a.recurrent else a.rollout_len)
    if a.num_minibatches > n_items:
        raise EpistrapError(f"agent.num_minibatches={a.num_minibatches}: more than the {n_items} items per batch")
    if a.collector not in ("sync", "async"):
        raise EpistrapError(f"agent.collector={a.collector!r}: expected sync or async")
    if a.lr <= 0:
        raise EpistrapError(f"agent.lr={a.lr}: must be > 0")


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def _minibatches(batch, agent_cfg, generator):
    """Sequences of seq_len steps (recurrent) or single steps, shuffled into num_minibatches."""
    if agent_cfg.recurrent:
        n, t = batch.shape
        items = batch.reshape(n, t // agent_cfg.seq_len, agent_cfg.seq_len).reshape(-1, agent_cfg.seq_len)
    else:
        items = batch.reshape(-1)
    perm = torch.randperm(items.shape[0], generator=generator)
    for idx in perm.chunk(int(agent_cfg.num_minibatches)):
        yield items[idx]


def train(cfg: DictConfig, run_dir: Path) -> dict:
    a = cfg.agent
    validate_agent(a, int(cfg.seed))
    validate_stressor(cfg.stressor, cfg.env)
    set_torch_threads(a.torch_threads)
    run_dir.mkdir(parents=True, exist_ok=True)
    resume = load_checkpoint(cfg.resume) if cfg.resume else None
    seed_everything(int(cfg.seed))

    probe = make_train_env(cfg.env, cfg.stressor, OmegaConf.merge(a, {"num_envs": 1}))
    obs_dim = probe.observation_spec["observation"].shape[-1]
    agent = build_agent(a, obs_dim, probe.action_spec)
    probe.close()
    actor, critic, policy, obs_norm = agent["actor"], agent["critic"], agent["policy"], agent["obs_norm"]
    action_dim = int(probe.action_spec.shape[-1])
    space = probe.action_spec.space  # batched [1, act_dim] spec: keep one row
    action_bounds = (space.low.reshape(-1, action_dim)[0].tolist(), space.high.reshape(-1, action_dim)[0].tolist())

    adv_module = GAE(gamma=a.gamma, lmbda=a.lmbda, value_network=critic, shifted=True, average_gae=False)
    loss_module = ClipPPOLoss(
        actor,
        critic,
        clip_epsilon=a.clip_epsilon,
        entropy_bonus=a.entropy_coeff > 0,
        entropy_coeff=a.entropy_coeff,
        critic_coeff=a.critic_coeff,
        loss_critic_type="l2",
        normalize_advantage=True,
    )
    optim = torch.optim.Adam(loss_module.parameters(), lr=a.lr, eps=1e-5)
    scaler = RunningReturnScaler(a.gamma)
    gen = torch.Generator().manual_seed(int(cfg.seed))
    frames, log_rows = 0, []
    if resume is not None:
        if resume["obs_dim"] != obs_dim:
            raise EpistrapError(f"resume={cfg.resume}: checkpoint obs dim {resume['obs_dim']} != env obs dim {obs_dim}")
        try:
            actor.load_state_dict(resume["actor"])
            critic.load_state_dict(resume["critic"])
            optim.load_state_dict(resume["optim"])
            scaler.load_state_dict(resume["reward_scaler"])
        except (RuntimeError, ValueError, KeyError) as e:
            raise EpistrapError(f"resume={cfg.resume}: checkpoint does not fit this agent config "
                                f"({str(e).strip().splitlines()[0][:160]})") from None
        gen.set_state(resume["generator"])
        torch.set_rng_state(resume["torch_rng"])
        frames, log_rows = int(resume["frames"]), list(resume.get("log_rows", []))

    frames_per_batch = a.num_envs * a.rollout_len
    total_iters = max(1, -(-int(a.total_frames) // frames_per_batch))
    remaining = max(0, total_iters * frames_per_batch - frames)
    logger = make_logger(cfg.logger, run_dir)

    def checkpoint(path: Path) -> None:
        save_checkpoint(
            path,
            actor=actor.state_dict(),
            critic=critic.state_dict(),
            optim=optim.state_dict(),
            reward_scaler=scaler.state_dict(),
            generator=gen.get_state(),
            torch_rng=torch.get_rng_state(),
            frames=frames,
            log_rows=log_rows,
            obs_dim=obs_dim,
            action_dim=action_dim,
            action_low=action_bounds[0],
            action_high=action_bounds[1],
            config=OmegaConf.to_container(cfg, resolve=True),
        )

    def write_log() -> None:
        atomic_write_csv(pd.DataFrame(log_rows), run_dir / "train_log.csv")

    t_start, next_ckpt = time.perf_counter(), frames + (a.checkpoint_interval or 10**18)
    recent: list[float] = [r["episode_return_mean"] for r in log_rows[-1:] if r["episode_return_mean"] == r["episode_return_mean"]]
    bar = tqdm(total=total_iters * frames_per_batch, initial=frames, unit="f", disable=not cfg.progress, dynamic_ncols=True)
    if remaining > 0:
        # each (re)start seeds the envs from (seed, frames) so a resumed run is reproducible too
        make = env_factory(cfg.env, cfg.stressor, a, agent["lstms"], seed=int(cfg.seed) + frames)
        if a.collector == "async":
            collector = Collector(make, policy, num_collectors=1, sync=False, frames_per_batch=frames_per_batch,
                                  total_frames=remaining, device=a.device)
        else:
            collector = Collector(make(), policy, frames_per_batch=frames_per_batch, total_frames=remaining,
                                  device=a.device)
        t_batch = time.perf_counter()
        for batch in collector:
            it = frames // frames_per_batch
            if a.anneal_lr:
                for g in optim.param_groups:
                    g["lr"] = a.lr * (1.0 - it / total_iters)
            done = batch["next", "done"]
            ep_ret = batch["next", "episode_reward"][done]
            ep_len = batch["next", "step_count"][done].float()
            if a.scale_rewards:
                batch["next", "reward"] = scaler(batch["next", "reward"], done)

            with torch.no_grad(), set_recurrent_mode(True):
                adv_module(batch)
            t_update = time.perf_counter()
            losses = []
            for _ in range(int(a.epochs)):
                for mb in _minibatches(batch, a, gen):
                    with set_recurrent_mode(True):
                        lv = loss_module(mb)
                    loss = lv["loss_objective"] + lv["loss_critic"] + lv.get("loss_entropy", torch.zeros(()))
                    optim.zero_grad(set_to_none=True)
                    loss.backward()
                    torch.nn.utils.clip_grad_norm_(loss_module.parameters(), a.max_grad_norm)
                    optim.step()
                    losses.append(torch.stack([lv["loss_objective"].detach(), lv["loss_critic"].detach()]))
            if a.normalize_obs:  # after the update: this batch was scored with the stats that collected it
                obs_norm.update(batch["observation"])
            collector.update_policy_weights_()

            frames += batch.numel()
            now = time.perf_counter()
            loss_mean = torch.stack(losses).mean(0).tolist()
            if ep_ret.numel():
                recent = ep_ret.tolist()
            row = {
                "frames": frames,
                "iteration": it + 1,
                "episode_return_mean": float(ep_ret.mean()) if ep_ret.numel() else float("nan"),
                "episode_length_mean": float(ep_len.mean()) if ep_len.numel() else float("nan"),
                "episodes": int(ep_ret.numel()),
                "loss_objective": loss_mean[0],
                "loss_critic": loss_mean[1],
                "lr": optim.param_groups[0]["lr"],
                "fps": frames_per_batch / (now - t_batch),
                "collect_s": t_update - t_batch,
                "update_s": now - t_update,
                "wall_s": now - t_start,
            }
            log_rows.append(row)
            t_batch = now
            if (it + 1) % cfg.logger.log_interval == 0:
                logger.log(row, frames)
                write_log()
            bar.update(batch.numel())
            ret_txt = f"{np.mean(recent):.0f}" if recent else "n/a"
            bar.set_postfix(fps=f"{row['fps']:.0f}", ret=ret_txt, refresh=False)
            if frames >= next_ckpt:
                checkpoint(run_dir / "checkpoint.pt")
                next_ckpt += a.checkpoint_interval
        collector.shutdown()
    bar.close()
    checkpoint(run_dir / "checkpoint.pt")
    write_log()

    wall = time.perf_counter() - t_start
    last = [r for r in log_rows[-10:] if r["episodes"] > 0]
    summary = {
        "status": "ok",
        "env": cfg.env.name,
        "gym_id": cfg.env.gym_id,
        "agent": a.name,
        "stressor": cfg.stressor.name if cfg.stressor is not None else None,
        "condition": (cfg.stressor.condition if cfg.stressor is not None else "C1"),
        "observation_stressor": half_names(cfg.stressor, cfg.env)[0],
        "dynamics_stressor": half_names(cfg.stressor, cfg.env)[1],
        "seed": int(cfg.seed),
        "frames": frames,
        "wall_s_this_run": wall,
        "fps_this_run": (frames - (int(resume["frames"]) if resume else 0)) / max(wall, 1e-9),
        "final_return_mean_last10": float(np.mean([r["episode_return_mean"] for r in last])) if last else None,
        "checkpoint": str(run_dir / "checkpoint.pt"),
        "resumed_from": str(cfg.resume) if cfg.resume else None,
    }
    atomic_write_text(run_dir / "summary.json", json.dumps(summary, indent=2))
    logger.close()
    return summary
