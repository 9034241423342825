"""The amortised belief network (paper Sec. 5.1, approximating joint beliefs): one batched GRU
over the features of (o_t, a_{t−1}) (``features.py``) whose summary h_t feeds one head per
factor of θ (``heads.py``), so the output at every step is q_t(θ) for the θ in force at t.

``losses`` is the sum of the heads' NLLs on the privileged targets, per row: the dynamics-kind
and observation-kind categoricals and the hidden-dims Bernoullis on every row, the delay
categorical on rows whose kind is ``action_delay``, each scale head on rows of its kind — the
NLL of the factorised q(θ) = q(kind) · q(parameter | kind) · q(obs kind) · Π_d q(hidden_d).
"""

from __future__ import annotations

import torch
from torch import nn

from epistrap.belief.features import FeatureSpec
from epistrap.belief.heads import BernoulliHead, CategoricalHead, ScaleHead
from epistrap.belief.nominal import NominalModel
from epistrap.belief.spec import BeliefSpec

FORMAT = "epistrap-belief-v1"


class BeliefNet(nn.Module):
    def __init__(
        self,
        spec: BeliefSpec,
        fs: FeatureSpec,
        hidden: int = 128,
        components: int = 1,
        residuals: bool = False,
        nominal_width: int = 128,
        nominal_masks: bool = False,
    ):
        super().__init__()
        self.spec, self.fs = spec, fs
        self.hidden, self.components = int(hidden), int(components)
        self.register_buffer("f_mean", torch.zeros(fs.dim))
        self.register_buffer("f_std", torch.ones(fs.dim))
        #: innovation features of a frozen nominal model (``nominal.py``), or None
        self.nominal = NominalModel(fs, nominal_width, nominal_masks) if residuals else None
        self.nominal_width, self.nominal_masks = int(nominal_width), bool(nominal_masks)
        extra = fs.action_lags * fs.obs_dim if residuals else 0
        self.inp = nn.Sequential(nn.Linear(fs.dim + extra, hidden), nn.ELU())
        self.gru = nn.GRU(hidden, hidden, batch_first=True)
        self.trunk = nn.Sequential(nn.Linear(hidden, hidden), nn.ELU())
        heads = {"dyn_kind": CategoricalHead(hidden, len(spec.dyn_kinds))}
        if "delay" in spec.heads and "action_delay" in spec.dyn_kinds:
            heads["delay"] = CategoricalHead(hidden, spec.max_delay)
        for k in spec.scale_kinds if "scale" in spec.heads else ():
            heads[f"scale_{k}"] = ScaleHead(hidden, components)
        if "obs_kind" in spec.heads:
            heads["obs_kind"] = CategoricalHead(hidden, len(spec.obs_kinds))
        if "hidden" in spec.heads:
            heads["hidden"] = BernoulliHead(hidden, spec.obs_dim)
        self.heads = nn.ModuleDict(heads)

    def set_normaliser(self, feats: torch.Tensor) -> None:
        """Feature mean / std from training rows ``[S, dim]`` (std floored at 1e-3)."""
        self.f_mean.copy_(feats.mean(0))
        self.f_std.copy_(feats.std(0).clamp_min(1e-3))

    def forward(self, x: torch.Tensor, h0: torch.Tensor | None = None):
        """``x [B, T, dim]`` raw features -> (head outputs ``[B, T, ...]``, h ``[1, B, H]``);
        normalised features are clipped to ±10 (a flag never on in training stays bounded)."""
        z = ((x - self.f_mean) / self.f_std).clamp(-10.0, 10.0)
        if self.nominal is not None:
            z = torch.cat([z, self.nominal.residuals(x, self.f_mean, self.f_std)], -1)
        z = self.inp(z)
        y, h = self.gru(z, h0)
        y = self.trunk(y)
        return {name: head(y) for name, head in self.heads.items()}, h

    def row_nll(self, outs: dict, tg: dict) -> dict[str, torch.Tensor]:
        """Per-row NLL of each head ``[B, T]`` (0 on rows a conditional head does not cover)."""
        out = {"dyn_kind": CategoricalHead.nll(outs["dyn_kind"], tg["dyn"])}
        kinds = self.spec.dyn_kinds
        if "delay" in self.heads:
            rows = tg["dyn"] == kinds.index("action_delay")
            nll = CategoricalHead.nll(outs["delay"], (tg["delay"] - 1).clamp_min(0))
            out["delay"] = torch.where(rows, nll, torch.zeros_like(nll))
        for k in self.spec.scale_kinds if "scale" in self.spec.heads else ():
            rows = tg["dyn"] == kinds.index(k)
            nll = ScaleHead.nll(outs[f"scale_{k}"], tg["log_scale"])
            out[f"scale_{k}"] = torch.where(rows, nll, torch.zeros_like(nll))
        if "obs_kind" in self.heads:
            out["obs_kind"] = CategoricalHead.nll(outs["obs_kind"], tg["obs_kind"])
        if "hidden" in self.heads:
            out["hidden"] = BernoulliHead.nll(outs["hidden"], tg["hidden"])
        return out

    def losses(self, outs: dict, tg: dict, valid: torch.Tensor) -> dict[str, torch.Tensor]:
        """Mean over valid rows of each head's row NLL; ``total`` = their sum (the joint NLL)."""
        n = valid.sum().clamp_min(1)
        per = {k: (v * valid).sum() / n for k, v in self.row_nll(outs, tg).items()}
        per["total"] = sum(per.values())
        return per

    def describe(self) -> dict:
        return {
            "hidden": self.hidden,
            "components": self.components,
            "residuals": self.nominal is not None,
            "nominal_width": self.nominal_width,
            "nominal_masks": self.nominal_masks,
        }


def save_belief(net: BeliefNet, path, extra: dict) -> None:
    from epistrap.utils import atomic_torch_save

    atomic_torch_save(
        {
            "format": FORMAT,
            "spec": net.spec.to_dict(),
            "features": net.fs.to_dict(),
            "model": net.describe(),
            "state_dict": net.state_dict(),
            **extra,
        },
        path,
    )


def net_from_checkpoint(ckpt: dict) -> BeliefNet:
    spec = BeliefSpec.from_dict(ckpt["spec"])
    net = BeliefNet(spec, FeatureSpec(**ckpt["features"]), **ckpt["model"])
    net.load_state_dict(ckpt["state_dict"])
    return net.eval()
