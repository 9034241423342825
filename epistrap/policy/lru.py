"""Linear Recurrent Unit (Orvieto et al. 2023) as a TorchRL-style recurrent module
(``agent.memory=lru``).

One layer: ``h_t = λ ⊙ h_{t-1} + γ ⊙ (B x_t)`` with a diagonal complex
``λ = exp(−exp(ν) + i·exp(θ))`` (so ``|λ| = exp(−exp(ν)) < 1`` for every parameter value: stable
by construction), ``γ = sqrt(1 − |λ|²)`` normalisation, ring initialisation (``|λ|`` uniform
on [r_min, r_max], phase on [0, max_phase]); output ``y_t = Re(C h_t) + D ⊙ x_t`` followed by a
GLU. ``is_init`` cuts the recurrence: the state entering a step with ``is_init`` is zero.

Recurrent mode (training, ``set_recurrent_mode(True)``, input ``[B, T, F]``): a parallel
associative scan over T (Hillis–Steele, log2 T steps; the reset enters as a zero decay), equal to
the step-by-step loop; sequential mode (collection, evaluation): one step. The state lives in the
tensordict as ``[..., 1, 2N]`` (real and imaginary parts) under the keys this module declares in
:meth:`make_tensordict_primer`, so collectors, ``evaluate`` and κ need nothing LRU-specific.
"""

from __future__ import annotations

import math

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import nn


def scan_linear(a: torch.Tensor, b: torch.Tensor, h0: torch.Tensor) -> torch.Tensor:
    """All h_t of h_t = a_t ⊙ h_{t-1} + b_t (t = 0..T-1, h_{-1} = h0) by a parallel prefix scan.
    a, b: [B, T, N] (complex); h0: [B, N]. Composition (a1, b1) then (a2, b2) =
    (a1 a2, a2 b1 + b2)."""
    b = b.clone()
    b[:, 0] = b[:, 0] + a[:, 0] * h0
    a = a.clone()
    step = 1
    T = a.shape[1]
    while step < T:
        a_prev = torch.ones_like(a)
        b_prev = torch.zeros_like(b)
        a_prev[:, step:], b_prev[:, step:] = a[:, :-step], b[:, :-step]
        b = a * b_prev + b
        a = a * a_prev
        step *= 2
    return b


class LRU(nn.Module):
    """The recurrence itself on plain tensors (no tensordict)."""

    def __init__(
        self,
        in_dim: int,
        state_dim: int,
        r_min: float = 0.4,
        r_max: float = 0.99,
        max_phase: float = 2 * math.pi,
    ):
        super().__init__()
        n = int(state_dim)
        u1, u2 = torch.rand(n), torch.rand(n)
        nu = torch.log(-0.5 * torch.log(u1 * (r_max**2 - r_min**2) + r_min**2))
        self.nu_log, self.theta_log = nn.Parameter(nu), nn.Parameter(torch.log(max_phase * u2))
        lam_abs = torch.exp(-torch.exp(nu))
        self.gamma_log = nn.Parameter(torch.log(torch.sqrt(1 - lam_abs**2)))
        self.B_re = nn.Parameter(torch.randn(n, in_dim) / math.sqrt(2 * in_dim))
        self.B_im = nn.Parameter(torch.randn(n, in_dim) / math.sqrt(2 * in_dim))
        self.C_re = nn.Parameter(torch.randn(in_dim, n) / math.sqrt(n))
        self.C_im = nn.Parameter(torch.randn(in_dim, n) / math.sqrt(n))
        self.D = nn.Parameter(torch.randn(in_dim))
        self.state_dim, self.in_dim = n, int(in_dim)

    def lam(self) -> torch.Tensor:
        return torch.exp(-torch.exp(self.nu_log) + 1j * torch.exp(self.theta_log))

    def forward(
        self, x: torch.Tensor, h0: torch.Tensor, is_init: torch.Tensor, parallel: bool = True
    ):
        """x [B, T, F], h0 [B, N] complex, is_init [B, T] bool -> (y [B, T, F], h [B, T, N])."""
        lam = self.lam()
        bx = (x.to(torch.cfloat) @ torch.complex(self.B_re, self.B_im).T) * torch.exp(
            self.gamma_log
        )
        a = lam.expand_as(bx) * (~is_init).unsqueeze(
            -1
        )  # a reset cuts the state that enters the step
        if parallel:
            h = scan_linear(a, bx, h0)
        else:
            out, prev = [], h0
            for t in range(x.shape[1]):
                prev = a[:, t] * prev + bx[:, t]
                out.append(prev)
            h = torch.stack(out, 1)
        y = (h @ torch.complex(self.C_re, self.C_im).T).real + self.D * x
        return y, h


class LRUModule(TensorDictModuleBase):
    """TorchRL-style wrapper: in_keys ``[input, state, "is_init"]``, out_keys
    ``[output, ("next", state)]``."""

    def __init__(
        self, input_size: int, hidden_size: int, in_keys, out_keys, state_dim: int | None = None
    ):
        super().__init__()
        self.in_keys, self.out_keys = [*in_keys, "is_init"], list(out_keys)
        n = int(state_dim or hidden_size)
        self.proj = nn.Linear(input_size, hidden_size)
        self.lru = LRU(hidden_size, n)
        self.glu = nn.Sequential(
            nn.LayerNorm(hidden_size), nn.Linear(hidden_size, 2 * hidden_size), nn.GLU()
        )
        self.state_dim = n

    def make_tensordict_primer(self):
        from torchrl.data import Unbounded
        from torchrl.envs import TensorDictPrimer

        return TensorDictPrimer(
            {self.in_keys[1]: Unbounded(shape=(1, 2 * self.state_dim))}, expand_specs=True
        )

    @property
    def recurrent_mode(self) -> bool:
        from torchrl.modules.tensordict_module.rnn import recurrent_mode

        return bool(recurrent_mode())

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        x_key, s_key = self.in_keys[0], self.in_keys[1]
        shape = td.shape
        if self.recurrent_mode:  # [B, T]: the stored state of the first step starts each sequence
            flat = (
                td
                if td.ndim == 2
                else td.unsqueeze(0)
                if td.ndim == 1
                else td.reshape(-1, shape[-1])
            )
            s0 = flat.get(s_key, None)
            s0 = s0[:, 0, 0] if s0 is not None else torch.zeros(flat.shape[0], 2 * self.state_dim)
        else:  # one step per env
            flat = td.reshape(-1).unsqueeze(-1)
            s0 = flat.get(s_key)[:, 0, 0]
        x = self.proj(flat.get(x_key))
        is_init = flat.get("is_init").squeeze(-1).bool()
        h0 = torch.complex(s0[..., : self.state_dim], s0[..., self.state_dim :])
        y, h = self.lru(x, h0, is_init, parallel=self.recurrent_mode)
        out = self.glu(y) + x
        state = torch.cat([h.real, h.imag], -1).unsqueeze(-2)  # [B, T, 1, 2N]
        flat.set(self.out_keys[0], out)
        flat.set(self.out_keys[1], state)
        if flat is not td:
            td.update(flat.reshape(shape))
        return td
