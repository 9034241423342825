"""The belief's output heads and their likelihoods (paper Sec. 5.2: a factorised θ, each factor
its own distribution). Every head maps the recurrent summary h_t to the parameters of one
factor, and its ``nll`` is the explicit negative log-likelihood of a target under them:

- :func:`categorical_nll` −log softmax(z)_y (dynamics kind, delay steps, observation kind);
- :func:`gaussian_nll` ½ log 2π + log σ + ½ ((y − μ)/σ)² (a scale's log, one component);
- :func:`mixture_nll` −log Σ_c w_c N(y; μ_c, σ_c) (a scale's log, C components);
- :func:`bernoulli_nll` −[y log p + (1 − y) log(1 − p)], p = sigmoid(z) (a dim is hidden).

The training loss is the sum of these NLLs on the privileged θ (``model.BeliefNet.losses``).
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

LOG_SIGMA_MIN, LOG_SIGMA_MAX = -6.0, 1.0
_HALF_LOG_2PI = 0.5 * math.log(2 * math.pi)


def categorical_nll(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """−log softmax(logits)[target] per row (``logits [..., n]``, ``target [...]`` long)."""
    logp = F.log_softmax(logits, dim=-1)
    return -logp.gather(-1, target.unsqueeze(-1)).squeeze(-1)


def gaussian_nll(y: torch.Tensor, mu: torch.Tensor, log_sigma: torch.Tensor) -> torch.Tensor:
    """−log N(y; μ, σ²) elementwise."""
    return _HALF_LOG_2PI + log_sigma + 0.5 * ((y - mu) * torch.exp(-log_sigma)) ** 2


def mixture_nll(y, logit_w, mu, log_sigma) -> torch.Tensor:
    """−log Σ_c softmax(logit_w)_c N(y; μ_c, σ_c²); ``y [...]``, the others ``[..., C]``."""
    logw = F.log_softmax(logit_w, dim=-1)
    return -torch.logsumexp(logw - gaussian_nll(y.unsqueeze(-1), mu, log_sigma), dim=-1)


def bernoulli_nll(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """−log Bernoulli(target; sigmoid(logits)) elementwise (target 0/1 float)."""
    return F.binary_cross_entropy_with_logits(logits, target, reduction="none")


class CategoricalHead(nn.Module):
    """Logits over ``n`` classes."""

    def __init__(self, hidden: int, n: int):
        super().__init__()
        self.n = int(n)
        self.linear = nn.Linear(hidden, self.n)

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        return self.linear(h)

    @staticmethod
    def nll(out: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        return categorical_nll(out, target)


class ScaleHead(nn.Module):
    """A C-component Gaussian mixture on log-scale (C = 1: one Gaussian). ``forward`` returns
    ``(logit_w, mu, log_sigma)``, each ``[..., C]``; σ is clamped to [e^−6, e^1]."""

    def __init__(self, hidden: int, components: int = 1):
        super().__init__()
        self.c = int(components)
        self.linear = nn.Linear(hidden, 3 * self.c)

    def forward(self, h: torch.Tensor):
        w, mu, ls = self.linear(h).split(self.c, dim=-1)
        return w, mu, ls.clamp(LOG_SIGMA_MIN, LOG_SIGMA_MAX)

    @staticmethod
    def nll(out, y: torch.Tensor) -> torch.Tensor:
        w, mu, ls = out
        if w.shape[-1] == 1:
            return gaussian_nll(y, mu[..., 0], ls[..., 0])
        return mixture_nll(y, w, mu, ls)


class BernoulliHead(nn.Module):
    """One logit per observation dim (the dim is hidden)."""

    def __init__(self, hidden: int, n: int):
        super().__init__()
        self.linear = nn.Linear(hidden, int(n))

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        return self.linear(h)

    @staticmethod
    def nll(out: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        """Summed over dims: independent Bernoullis, one joint NLL per row."""
        return bernoulli_nll(out, target).sum(-1)
