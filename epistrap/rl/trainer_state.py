"""The checkpoint half of :class:`epistrap.rl.trainer.PPOTrainer`: what a checkpoint holds,
how a run resumes from one (also onto a wider input, ``agent.widen_inputs``), the snapshots that
``agent.keep_checkpoints`` keeps, and the trainer hook ``evaluate`` reads."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import torch
from omegaconf import OmegaConf

from epistrap.policy.checkpoint import save_checkpoint
from epistrap.policy.inputs import SPEC_KEY, recorded_spec
from epistrap.utils import EpistrapError


class CheckpointMixin:
    """Needs the trainer's ``agent``, ``optim``, ``reward_scaler``, ``generator``, ``frames``,
    ``log_rows``, ``obs_dim``, ``action_spec``, ``cfg`` / ``a``, ``episodes`` and ``run_dir``."""

    #: other trainers whose checkpoints this one resumes from (same state, e.g. PPO's)
    resumes_from: tuple[str, ...] = ()

    # ---------------------------------------------------------------- resume
    @staticmethod
    def evaluation_info(ckpt: dict) -> dict:
        """What ``epistrap evaluate`` logs from this trainer's checkpoint beside the actor
        (the trainer hook: the evaluator never reads trainer-specific checkpoint keys).
        Plain PPO: nothing."""
        return {}

    def state_dict(self) -> dict[str, Any]:
        """Everything a resume needs; also what ``evaluate`` reads (actor, config, dims, bounds)."""
        dim = int(self.action_spec.shape[-1])
        space = self.action_spec.space  # batched [1, act_dim] spec: keep one row
        return {
            "actor": self.agent.actor.state_dict(),
            "critic": self.agent.critic.state_dict(),
            "optim": self.optim.state_dict(),
            "reward_scaler": self.reward_scaler.state_dict(),
            "generator": self.generator.get_state(),
            "torch_rng": torch.get_rng_state(),
            "frames": self.frames,
            "log_rows": self.log_rows,
            "obs_dim": self.obs_dim,
            "action_dim": dim,
            "action_low": space.low.reshape(-1, dim)[0].tolist(),
            "action_high": space.high.reshape(-1, dim)[0].tolist(),
            "config": OmegaConf.to_container(self.cfg, resolve=True),
            SPEC_KEY: self.input_spec(),
        }

    def input_spec(self) -> dict:
        """The policy's blocks after the observation, as the checkpoint records them
        (:func:`epistrap.policy.inputs.recorded_spec`); computed once per run."""
        if getattr(self, "_input_spec", None) is None:
            space = self.action_spec.space
            dim = int(self.action_spec.shape[-1])
            self._input_spec = recorded_spec(
                self.a, self.obs_dim, space.low.reshape(-1, dim)[0].numpy(),
                space.high.reshape(-1, dim)[0].numpy(), self.cfg.env.get("gym_id"),
            )  # fmt: skip
        return self._input_spec

    def load_state_dict(self, state: dict[str, Any], source: str = "checkpoint") -> None:
        if self.a.widen_inputs and state["obs_dim"] != self.obs_dim:
            from epistrap.policy.widen import widen_checkpoint

            try:
                state = widen_checkpoint(state, self.agent.actor, self.agent.critic, self.optim,
                                         self.obs_dim)  # fmt: skip
            except EpistrapError as e:
                raise EpistrapError(f"resume={source}: {e}") from None
        if state["obs_dim"] != self.obs_dim:
            raise EpistrapError(
                f"resume={source}: checkpoint obs dim {state['obs_dim']} "
                f"!= env obs dim {self.obs_dim}"
            )
        trainer = state.get("config", {}).get("agent", {}).get("trainer") or "ppo"
        # a variant whose state is PPO's (a loss term more) may start from a PPO checkpoint
        if trainer != (self.a.get("trainer") or "ppo") and trainer not in self.resumes_from:
            raise EpistrapError(
                f"resume={source}: checkpoint was written by trainer {trainer!r}, "
                f"this run uses {self.a.get('trainer') or 'ppo'!r}"
            )
        norm = bool(state.get("config", {}).get("agent", {}).get("norm_features", True))
        if norm != bool(self.a.get("norm_features", True)):  # same weights, other inputs
            raise EpistrapError(
                f"resume={source}: checkpoint was trained with agent.norm_features={norm}, "
                f"this run sets {not norm}: set agent.norm_features={norm}"
            )
        try:
            self.agent.actor.load_state_dict(state["actor"])
            self.agent.critic.load_state_dict(state["critic"])
            self.optim.load_state_dict(state["optim"])
            self.reward_scaler.load_state_dict(state["reward_scaler"])
        except (RuntimeError, ValueError, KeyError) as e:
            raise EpistrapError(
                f"resume={source}: checkpoint does not fit this agent config "
                f"({str(e).strip().splitlines()[0][:160]})"
            ) from None
        self.generator.set_state(state["generator"])
        torch.set_rng_state(state["torch_rng"])
        self.frames, self.log_rows = int(state["frames"]), list(state.get("log_rows", []))
        if source != "checkpoint":
            self.episodes.carry_from(source, self.frames)

    def save(self, path: Path) -> None:
        save_checkpoint(path, **self.state_dict())
        self.write_episodes()

    def keep_snapshot(self) -> None:
        """Copy the latest checkpoint to checkpoints/frames_<N>.pt (agent.keep_checkpoints)."""
        if self.a.keep_checkpoints:
            snap = self.run_dir / "checkpoints" / f"frames_{self.frames:08d}.pt"
            snap.parent.mkdir(exist_ok=True)
            tmp = snap.with_suffix(".tmp")
            shutil.copyfile(self.run_dir / "checkpoint.pt", tmp)
            tmp.replace(snap)
