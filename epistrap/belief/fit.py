"""Fitting a :class:`~epistrap.belief.model.BeliefNet` to episodes (paper Sec. 5.1: an
amortised posterior, trained by maximum likelihood on the privileged θ of simulated episodes).

Truncated BPTT over chunks: the training episodes are grouped by length into batches of
``batch_episodes``, each batch padded and run from t = 0 in chunks of ``chunk`` steps, the GRU
state carried from chunk to chunk (detached), one Adam update per chunk, so the belief learns to
run over whole 1000-step episodes. Validation episodes (a fixed ``val_frac`` by a hash of the
episode) are scored whole. Resumable: :meth:`BeliefFitter.state_dict` holds the weights, the
optimiser, the position in the epoch and the log, saved at batch boundaries.
"""

from __future__ import annotations

import time

import numpy as np
import torch

from epistrap.belief.features import episode_features
from epistrap.belief.model import BeliefNet
from epistrap.belief.nominal import fit_nominal, nominal_rows
from epistrap.belief.targets import targets_from_theta


def prepare(net: BeliefNet, data: dict) -> dict[str, torch.Tensor]:
    """Features and targets of every row as tensors (one pass over the episodes)."""
    feats = np.zeros((len(data["obs"]), net.fs.dim), dtype=np.float32)
    for s, n in zip(data["ep_start"], data["ep_len"], strict=True):
        feats[s : s + n] = episode_features(net.fs, data["obs"][s : s + n], data["act"][s : s + n])
    tg = targets_from_theta(data["theta"], net.spec)
    return {
        "x": torch.from_numpy(feats),
        "dyn": torch.from_numpy(tg["dyn"]),
        "delay": torch.from_numpy(tg["delay"]),
        "log_scale": torch.from_numpy(tg["log_scale"]),
        "obs_kind": torch.from_numpy(data["obs_kind"].astype(np.int64)),
        "hidden": torch.from_numpy(data["hidden"].astype(np.float32)),
    }


def split_episodes(data: dict, val_frac: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(train, validation) episode indices: a fixed fraction by a seeded permutation."""
    n = len(data["ep_len"])
    perm = np.random.default_rng([int(seed), 0x5A11]).permutation(n)
    n_val = int(round(val_frac * n)) if n > 1 else 0
    return np.sort(perm[n_val:]), np.sort(perm[:n_val])


def group_by_length(lens: np.ndarray, episodes: np.ndarray, size: int) -> list[np.ndarray]:
    order = episodes[np.argsort(-lens[episodes], kind="stable")]
    return [order[i : i + size] for i in range(0, len(order), size)]


class BeliefFitter:
    """Truncated-BPTT training of ``net`` on ``data`` (see the module docstring)."""

    def __init__(self, net: BeliefNet, data: dict, tcfg, seed: int = 0, fresh: bool = True):
        self.net, self.cfg, self.seed = net, tcfg, int(seed)
        self.rows = prepare(net, data)
        self.start, self.lens = data["ep_start"], data["ep_len"]
        self.train_eps, self.val_eps = split_episodes(data, float(tcfg.val_frac), seed)
        self.batches = group_by_length(self.lens, self.train_eps, int(tcfg.batch_episodes))
        train_rows = np.concatenate(
            [np.arange(self.start[e], self.start[e] + self.lens[e]) for e in self.train_eps]
        )
        net.set_normaliser(self.rows["x"][torch.from_numpy(train_rows)])
        self.nominal_mse: float | None = None
        if net.nominal is not None:  # stage 1 (``nominal.py``); a resumed state brings its own
            idx = nominal_rows(self.rows, self.start, self.lens, self.train_eps)
            epochs = int(getattr(tcfg, "nominal_epochs", 8))
            self.nominal_mse = fit_nominal(net, self.rows, idx, epochs, seed) if fresh else None
            for p in net.nominal.parameters():
                p.requires_grad_(False)
        params = [p for n, p in net.named_parameters() if not n.startswith("nominal.")]
        self.opt = torch.optim.Adam(
            params, lr=float(tcfg.lr), weight_decay=float(tcfg.weight_decay)
        )
        chunk = int(tcfg.chunk)
        per_epoch = sum(-(-int(self.lens[b].max()) // chunk) for b in self.batches)
        self.total = max(1, per_epoch * int(tcfg.epochs))
        self.update, self.epoch, self.pos, self.rows_seen, self.wall = 0, 0, 0, 0, 0.0
        self.log: list[dict] = []
        #: the weights of the logged step with the lowest validation NLL (``select_best``)
        self.best: dict | None = None
        self._window: list[dict] = []

    def batch(self, eps: np.ndarray) -> tuple[dict, torch.Tensor]:
        """Padded ``[B, L]`` tensors of the episodes ``eps`` and their valid-row mask."""
        L = int(self.lens[eps].max())
        t = torch.arange(L)
        lens = torch.as_tensor(self.lens[eps])
        idx = torch.as_tensor(self.start[eps])[:, None] + torch.minimum(t[None], lens[:, None] - 1)
        return {k: v[idx] for k, v in self.rows.items()}, t[None] < lens[:, None]

    def lr_now(self) -> float:
        lr = float(self.cfg.lr)
        if not self.cfg.lr_decay:
            return lr
        return lr * max(0.1, 1.0 - self.update / self.total)

    def train_batch(self, eps: np.ndarray) -> None:
        tg, valid = self.batch(eps)
        h, chunk = None, int(self.cfg.chunk)
        for s in range(0, valid.shape[1], chunk):
            sl = slice(s, s + chunk)
            outs, h = self.net(tg["x"][:, sl], h)
            per = self.net.losses(outs, {k: v[:, sl] for k, v in tg.items()}, valid[:, sl])
            for g in self.opt.param_groups:
                g["lr"] = self.lr_now()
            self.opt.zero_grad()
            per["total"].backward()
            torch.nn.utils.clip_grad_norm_(self.net.parameters(), float(self.cfg.max_grad_norm))
            self.opt.step()
            h = h.detach()
            self.update += 1
            self.rows_seen += int(valid[:, sl].sum())
            self._window.append({k: float(v.detach()) for k, v in per.items()})

    @torch.no_grad()
    def validate(self) -> dict[str, float]:
        """Validation NLL per head (mean per row), kind accuracy (all rows, shifted rows) and
        observation-kind accuracy, whole episodes from t = 0."""
        self.net.eval()
        sums: dict[str, float] = {}
        n = hit = n_shift = hit_shift = hit_obs = 0
        for eps in group_by_length(self.lens, self.val_eps, 64):
            tg, valid = self.batch(eps)
            outs, _ = self.net(tg["x"])
            for k, v in self.net.row_nll(outs, tg).items():
                sums[k] = sums.get(k, 0.0) + float((v * valid).sum())
            pred = outs["dyn_kind"].argmax(-1)
            shifted = valid & (tg["dyn"] > 0)
            n, n_shift = n + int(valid.sum()), n_shift + int(shifted.sum())
            hit += int(((pred == tg["dyn"]) & valid).sum())
            hit_shift += int(((pred == tg["dyn"]) & shifted).sum())
            if "obs_kind" in outs:
                hit_obs += int(((outs["obs_kind"].argmax(-1) == tg["obs_kind"]) & valid).sum())
        self.net.train()
        out = {f"val_{k}": v / max(n, 1) for k, v in sums.items()}
        out["val_nll"] = sum(out.values())
        out["val_kind_acc"] = hit / max(n, 1)
        out["val_kind_acc_shifted"] = hit_shift / max(n_shift, 1) if n_shift else float("nan")
        out["val_obs_kind_acc"] = hit_obs / max(n, 1) if "obs_kind" in self.net.heads else 1.0
        return out

    def log_row(self) -> dict:
        """One ``belief_log.csv`` row: training losses averaged since the last row, validation."""
        window, self._window = self._window, []
        row = {"step": self.update, "epoch": self.epoch, "rows": self.rows_seen}
        for k in window[0] if window else ():
            name = "loss" if k == "total" else f"loss_{k}"
            row[name] = float(np.mean([w[k] for w in window]))
        row.update(self.validate())
        row["lr"], row["wall_s"] = self.lr_now(), round(self.wall, 2)
        if self.best is None or row["val_nll"] < self.best["val_nll"]:
            state = {k: v.clone() for k, v in self.net.state_dict().items()}
            self.best = {"step": self.update, "val_nll": row["val_nll"], "net": state}
        self.log.append(row)
        self.last_eval = self.update
        return row

    def run(self, progress: bool = False, on_checkpoint=None) -> list[dict]:
        """Train to ``epochs`` (from wherever a resumed state left off); ``on_checkpoint(self)``
        every ``checkpoint_every`` updates (at the next batch boundary) and at the end."""
        from epistrap.utils.progress import progress_bar

        every, ck_every = int(self.cfg.eval_every), int(self.cfg.checkpoint_every)
        self.last_eval = getattr(self, "last_eval", 0)
        self.last_ckpt = getattr(self, "last_ckpt", 0)
        t0 = time.time() - self.wall
        with progress_bar(
            total=self.total, initial=self.update, desc="belief", unit="upd", disable=not progress
        ) as bar:
            while self.epoch < int(self.cfg.epochs):
                order = np.random.default_rng([self.seed, self.epoch]).permutation(
                    len(self.batches)
                )
                while self.pos < len(order):
                    before = self.update
                    self.train_batch(self.batches[order[self.pos]])
                    self.pos += 1
                    self.wall = time.time() - t0
                    bar.update(self.update - before)
                    if self.update - self.last_eval >= every:
                        bar.set_postfix(val_nll=f"{self.log_row()['val_nll']:.3f}")
                    if on_checkpoint and self.update - self.last_ckpt >= ck_every:
                        self.last_ckpt = self.update
                        on_checkpoint(self)
                self.epoch, self.pos = self.epoch + 1, 0
        if self.update != self.last_eval or not self.log:
            self.log_row()
        if on_checkpoint:
            on_checkpoint(self)
        return self.log

    def state_dict(self) -> dict:
        keys = (
            "update",
            "epoch",
            "pos",
            "rows_seen",
            "wall",
            "log",
            "last_eval",
            "last_ckpt",
            "best",
            "nominal_mse",
        )
        return {
            "net": self.net.state_dict(),
            "opt": self.opt.state_dict(),
            **{k: getattr(self, k, 0) for k in keys},
        }

    def load_state_dict(self, state: dict) -> None:
        self.net.load_state_dict(state["net"])
        self.opt.load_state_dict(state["opt"])
        for k in ("update", "epoch", "pos", "rows_seen", "wall", "log", "last_eval", "last_ckpt"):
            setattr(self, k, state[k])
        self.best = state.get("best")
        self.nominal_mse = state.get("nominal_mse", self.nominal_mse)
