"""``agent.collector=lean`` / ``lean_sync``: the fused policy stepping the gymnasium vector env
directly, writing each step into a preallocated batch (issue #24's collection bound).

TorchRL's ``Collector`` over ``GymWrapper`` + transforms spends 17–31 % of collection on its
per-step plumbing (tensordict step/reset bookkeeping, transforms, ``step_mdp``), and the policy's
tensordict handling costs several times the LSTM step itself. Here one step is: the policy on
plain tensors (:func:`~epistrap.rl.fused.rnn_step`, :func:`~epistrap.rl.fused.sample_step`,
the same code the fused TorchRL policy runs), ``venv.step``, and slice writes into the batch.

The batch has the keys, shapes, dtypes and semantics of the TorchRL batch the trainer reads
(``InitTracker``, ``DoubleToFloat``, ``StepCounter``, ``RewardSum`` and the recurrent-state
primers): at a done step ``("next", "observation")`` is the episode's last observation and the
next row starts from the reset with ``is_init`` set, zero states, counters and return. Same
numbers as TorchRL's sync collector for the same seeds (``tests/test_lean_collector.py``).
For a trainer with the risk cost (MaxInfo-PPO) the batch also holds the env info's ``cost`` and
``nominal`` (the root's in float64, ``next``'s in float32, as TorchRL's info reader writes them).
``collector/traj_ids`` is left out (nothing reads it).

``lean`` runs the rollout in one worker process that collects batch k+1 while the trainer updates
on batch k (the async layout). As in TorchRL's async collector, the worker's modules share the
trainer's parameter storage: the weights it samples with move while the update runs beside it.
(Handing weights over whole at batch boundaries instead — every batch from one version, one
update old — made the data about 6x staler by the first minibatch's KL: ``kl_lag`` 0.063 against
0.011, half the samples clipped before the first step; docs/benchmarks.md.)
"""

from __future__ import annotations

import multiprocessing as mp
import queue
import time
import traceback
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDict
from torch import nn

from epistrap.policy.networks import Agent
from epistrap.rl.fused import rnn_step, sample_step, state_keys
from epistrap.utils import EpistrapError

#: how long the trainer waits for a worker message before checking the worker is alive (s)
POLL_S = 1.0


def _pieces(agent: Agent) -> nn.ModuleList:
    """Every module the collection policy reads (its weights and the normaliser's statistics)."""
    mods = (agent.obs_norm, agent.actor_memory, agent.critic_memory, agent.loc_net, agent.value_net)
    return nn.ModuleList([m for m in mods if m is not None])


def _memories(agent: Agent) -> list:
    return [m for m in (agent.actor_memory, agent.critic_memory) if m is not None]


def batch_buffer(num_envs: int, rollout_len: int, obs_dim: int, act_dim: int, agent: Agent,
                 info_keys: tuple = ()):  # fmt: skip
    """A zeroed ``[num_envs, rollout_len]`` TensorDict with the TorchRL batch's entries;
    ``info_keys``: trainer-only scalars read from the env's info into ``("next", key)``."""
    n, t = num_envs, rollout_len

    def f(*shape, dtype=torch.float32):
        return torch.zeros(n, t, *shape, dtype=dtype)

    step = {
        "done": f(1, dtype=torch.bool),
        "terminated": f(1, dtype=torch.bool),
        "truncated": f(1, dtype=torch.bool),
        "episode_reward": f(1),
        "step_count": f(1, dtype=torch.int64),
        "is_init": f(1, dtype=torch.bool),
        "observation": f(obs_dim),
    }
    states = {}
    for m in _memories(agent):
        rnn = m.lstm if hasattr(m, "lstm") else m.gru
        for k in state_keys(m):
            states[k] = f(rnn.num_layers, rnn.hidden_size)
    root = {k: v.clone() for k, v in step.items()}
    root.update(states, action=f(act_dim), action_log_prob=f(), state_value=f(1))
    root.update({k: f(dtype=torch.float64) for k in info_keys})  # as TorchRL's reset writes them
    nxt = {**step, **{k: v.clone() for k, v in states.items()}, "reward": f(1)}
    nxt.update({k: f() for k in info_keys})
    names = [None, "time"]  # the collector's time mark, which GAE reads
    return TensorDict({**root, "next": TensorDict(nxt, [n, t], names=names)}, [n, t], names=names)


class LeanRollout:
    """N envs stepped by the fused policy, ``rollout_len`` steps per :meth:`collect`; the envs'
    state (episodes, memories, counters) carries over from one batch to the next."""

    def __init__(self, venv, agent: Agent, rollout_len: int, seed: int, info_keys: tuple = ()):
        self.venv, self.agent, self.rollout_len = venv, agent, int(rollout_len)
        self.info_keys = tuple(info_keys)
        self.n = venv.num_envs
        self.keys = [(m, state_keys(m)) for m in _memories(agent)]
        venv.reset(seed=int(seed))  # GymWrapper.set_seed, then the collector's own reset
        obs, info = venv.reset()
        self.info = {
            k: torch.from_numpy(np.asarray(info[k], dtype=np.float64)) for k in self.info_keys
        }
        self.obs = torch.from_numpy(np.asarray(obs)).to(torch.float32)
        self.is_init = torch.ones(self.n, dtype=torch.bool)
        self.count = torch.zeros(self.n, dtype=torch.int64)
        self.ep_return = torch.zeros(self.n)
        self.states = None  # set from the first buffer's shapes

    @torch.no_grad()
    def _policy(self, obs, is_init):
        a = self.agent
        x = a.obs_norm(obs)
        embeds, new, i = [], [], 0
        for m, keys in self.keys:
            y, s = rnn_step(m, x, self.states[i : i + len(keys)], is_init)
            embeds.append(y)
            new.extend(s)
            i += len(keys)
        ea, ec = embeds if embeds else (x, x)
        return (*sample_step(a, ea, ec), new)

    def collect(self, buf: TensorDict) -> None:
        """Fill ``buf`` (from :func:`batch_buffer`) with the next ``rollout_len`` steps."""
        names = [k for _, keys in self.keys for k in keys]
        root, nxt = {k: buf[k] for k in buf.keys() if k != "next"}, buf["next"]
        nxt = {k: nxt[k] for k in nxt.keys()}
        if self.states is None:
            self.states = [torch.zeros_like(root[k][:, 0]) for k in names]
        for t in range(self.rollout_len):
            self._step(t, root, nxt, names)

    def _step(self, t: int, root: dict, nxt: dict, names: list) -> None:
        root["observation"][:, t] = self.obs
        for k in self.info_keys:  # the root: the previous step's, in float64 (as TorchRL's)
            root[k][:, t] = self.info[k]
        root["is_init"][:, t, 0] = self.is_init
        root["step_count"][:, t, 0] = self.count
        root["episode_reward"][:, t, 0] = self.ep_return
        for k, v in zip(names, self.states, strict=True):
            root[k][:, t] = torch.where(self.is_init.reshape(-1, 1, 1), 0.0, v)
        action, log_prob, value, new = self._policy(self.obs, self.is_init)
        root["action"][:, t], root["action_log_prob"][:, t] = action, log_prob
        root["state_value"][:, t] = value
        obs, reward, terminated, truncated, info = self.venv.step(action.numpy())
        done = np.logical_or(terminated, truncated)
        last = np.asarray(obs)
        if done.any():  # SAME_STEP autoreset: obs is the reset one, the episode's last is in info
            last = last.copy()
            for i in np.flatnonzero(done):
                last[i] = info["final_obs"][i]
        r = torch.from_numpy(np.asarray(reward)).to(torch.float32)
        self.count, self.ep_return = self.count + 1, self.ep_return + r
        d = torch.from_numpy(done)
        nxt["observation"][:, t] = torch.from_numpy(last).to(torch.float32)
        nxt["reward"][:, t, 0], nxt["step_count"][:, t, 0] = r, self.count
        nxt["episode_reward"][:, t, 0], nxt["done"][:, t, 0] = self.ep_return, d
        nxt["terminated"][:, t, 0] = torch.from_numpy(np.asarray(terminated))
        nxt["truncated"][:, t, 0] = torch.from_numpy(np.asarray(truncated))
        for k, v in zip(names, new, strict=True):
            nxt[k][:, t] = v
        for k in self.info_keys:  # at a done step RiskCost's reset info holds the last step's
            self.info[k] = torch.from_numpy(np.asarray(info[k], dtype=np.float64))
            nxt[k][:, t] = self.info[k].to(torch.float32)
        self.states, self.is_init = list(new), d
        self.obs = torch.from_numpy(np.asarray(obs)).to(torch.float32)
        self.count = torch.where(d, 0, self.count)
        self.ep_return = torch.where(d, 0.0, self.ep_return)


class LeanCollector:
    """Iterates ``[num_envs, rollout_len]`` batches until ``total_frames``, like TorchRL's
    ``Collector``: ``update_policy_weights_()`` after each update, ``shutdown()`` at the end.
    ``worker=True`` (``agent.collector=lean``) collects in a separate process; otherwise in this
    one with this process's RNG (``lean_sync``, bit-reproducible). ``env_processes``: the vector
    env starts processes of its own (``agent.vector=async``), so the worker may not be daemonic."""

    def __init__(self, make_venv: Callable, agent: Agent, *, obs_dim: int, act_dim: int,
                 num_envs: int, rollout_len: int, total_frames: int, seed: int,
                 worker: bool, run_dir: Path | None = None,
                 env_processes: bool = False, info_keys: tuple = ()):  # fmt: skip
        self.agent, self.worker = agent, bool(worker)
        #: seconds the last batch took to collect (in the worker, beside the update)
        self.collect_s = float("nan")
        self.batches = max(0, -(-int(total_frames) // (num_envs * rollout_len)))
        self.buf = batch_buffer(num_envs, rollout_len, obs_dim, act_dim, agent, info_keys)
        if not self.worker:
            self.rollout = LeanRollout(make_venv(), agent, rollout_len, seed, info_keys)
            return
        self.buf.share_memory_()
        _pieces(agent).share_memory()  # in place: the worker's modules alias these weights
        ctx = mp.get_context("spawn")
        self.cmd, self.out = ctx.Queue(), ctx.Queue()
        args = (make_venv, agent, self.buf, self.cmd, self.out, rollout_len, int(seed), run_dir,
                tuple(info_keys))  # fmt: skip
        # daemonic (gone with the trainer) unless it starts env processes of its own
        self.proc = ctx.Process(target=_worker_main, args=args, daemon=not env_processes)
        self.proc.start()

    def __iter__(self) -> Iterator[TensorDict]:
        for k in range(self.batches):
            if not self.worker:
                t0 = time.perf_counter()
                self.rollout.collect(self.buf)
                self.collect_s = time.perf_counter() - t0
                yield self.buf.clone()
                continue
            if k == 0:
                self.cmd.put("go")
            self.collect_s = self._wait()
            batch = self.buf.clone()
            if k + 1 < self.batches:  # the next batch starts now, beside the update
                self.cmd.put("go")
            yield batch

    def _wait(self) -> float:
        """The worker's next message: its seconds collecting the batch, or its error."""
        while True:
            try:
                kind, text = self.out.get(timeout=POLL_S)
            except queue.Empty:
                if not self.proc.is_alive():
                    raise EpistrapError(
                        f"agent.collector=lean: the collector worker died (exit code "
                        f"{self.proc.exitcode})"
                    ) from None
                continue
            if kind == "error":
                raise EpistrapError(f"agent.collector=lean: the collector worker failed: {text}")
            return float(text)

    def update_policy_weights_(self) -> None:
        """Nothing to send: the worker's modules share the trainer's parameter and normaliser
        storage, so it reads the weights as the optimiser writes them (as TorchRL's async worker,
        whose policy is pickled into shared memory, does)."""

    def shutdown(self) -> None:
        if not self.worker:
            self.rollout.venv.close()
            return
        if self.proc.is_alive():
            self.cmd.put("stop")
            self.proc.join(timeout=30)
        if self.proc.is_alive():
            self.proc.terminate()
            self.proc.join(timeout=5)


def _worker_main(make_venv, agent, buf, cmd, out, rollout_len, seed, run_dir, info_keys):
    """The worker process: build the envs (signals left to the trainer, library chatter to
    ``run_dir``, as TorchRL's async worker), then one batch per "go" until "stop"."""
    from epistrap.rl.signals import worker_env

    torch.set_num_threads(1)
    torch.manual_seed(seed)
    venv = None
    try:
        venv = worker_env(make_venv, run_dir)
        rollout = LeanRollout(venv, agent, rollout_len, seed, info_keys)
        while cmd.get() == "go":
            t0 = time.perf_counter()
            rollout.collect(buf)
            out.put(("batch", time.perf_counter() - t0))
    except Exception as err:  # the trainer raises it with the worker's traceback's last line
        out.put(("error", f"{type(err).__name__}: {err}\n{traceback.format_exc(limit=3)}"))
    finally:
        if venv is not None:
            venv.close()
