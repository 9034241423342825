"""Fine-tuning onto a wider input (``agent.widen_inputs=true`` with ``resume=``; issue #21).

A checkpoint whose policy read ``d_old`` inputs (e.g. ``robust_single``: observation + previous
action) resumes into a run whose policy reads ``d_new > d_old`` (the same + the belief's
features, appended at the end). Every weight that reads the inputs keeps its columns for the old
inputs and gets zero columns for the new ones; the observation normaliser's statistics get mean
0, variance 1 for them. So the widened policy starts as the old one acts (the new inputs are
multiplied by zero) and PPO learns how much to read them — RMA's adaptation phase without its
privileged teacher (Kumar et al. 2021), and the "zero-initialised belief inputs" design of
docs/belief_agent.md. Adam's moments for the new columns start at zero.

The same start without a checkpoint (``agent.zero_features=true``, :func:`zero_feature_inputs`):
a fresh policy whose weights on the feature columns are zero, so it first learns as one that
does not read them.
"""

from __future__ import annotations

import torch

from epistrap.utils import EpistrapError


def _widen_tensor(key: str, old: torch.Tensor, new_shape: torch.Size, extra: int) -> torch.Tensor:
    """``old`` padded on its last axis by ``extra`` (zeros; ones for a variance buffer)."""
    if old.shape == new_shape:
        return old
    if old.shape[:-1] != new_shape[:-1] or new_shape[-1] - old.shape[-1] != extra:
        raise EpistrapError(
            f"agent.widen_inputs: {key} has shape {tuple(old.shape)}, this run's is "
            f"{tuple(new_shape)}; only the input width may differ (by {extra})"
        )
    fill = torch.ones if key.endswith(".var") else torch.zeros
    pad = fill(*old.shape[:-1], extra, dtype=old.dtype)
    return torch.cat([old, pad], dim=-1)


def widen_module_state(old: dict, target: dict, extra: int, what: str) -> dict:
    """``old`` (a module's state dict) made to fit ``target``'s shapes (same keys)."""
    if set(old) != set(target):
        differ = sorted(set(target) ^ set(old))[:3]
        raise EpistrapError(f"agent.widen_inputs: the {what} differs in more than its input "
                            f"width (keys {differ})")  # fmt: skip
    return {k: _widen_tensor(f"{what}.{k}", v, target[k].shape, extra) for k, v in old.items()}


def widen_optim_state(old: dict, params: list[torch.Tensor], extra: int) -> dict:
    """An Adam state dict whose moments are padded like the parameters they belong to."""
    state = {}
    for idx, st in old["state"].items():
        shape = params[int(idx)].shape
        state[idx] = {
            k: _widen_tensor(f"optim.{idx}.{k}", v, shape, extra)
            if torch.is_tensor(v) and v.dim() > 0
            else v
            for k, v in st.items()
        }
    return {**old, "state": state}


def widen_checkpoint(ckpt: dict, actor, critic, optim, obs_dim: int) -> dict:
    """``ckpt`` (a trainer checkpoint) with its actor, critic and optimizer widened to
    ``obs_dim`` inputs; a one-line error when it is not narrower or differs elsewhere."""
    extra = int(obs_dim) - int(ckpt["obs_dim"])
    if extra <= 0:
        raise EpistrapError(
            f"agent.widen_inputs: the checkpoint reads {ckpt['obs_dim']} inputs, this run "
            f"{obs_dim}; widening needs more inputs than the checkpoint has"
        )
    params = [p for g in optim.param_groups for p in g["params"]]
    return {
        **ckpt,
        "actor": widen_module_state(ckpt["actor"], actor.state_dict(), extra, "actor"),
        "critic": widen_module_state(ckpt["critic"], critic.state_dict(), extra, "critic"),
        "optim": widen_optim_state(ckpt["optim"], params, extra),
        "obs_dim": int(obs_dim),
    }


def zero_feature_inputs(modules, obs_dim: int, width: int) -> int:
    """Zero the last ``width`` input columns of every weight in ``modules`` that reads the
    ``obs_dim``-wide policy input (an LSTM/GRU's ``weight_ih_l0``, an LRU's or MLP's first
    projection: 2-D, last axis ``obs_dim``, not a hidden-to-hidden ``*_hh*``). Returns how many
    weights were changed; a one-line error when none reads the input."""
    seen, changed = set(), 0
    for module in modules if 0 < int(width) <= obs_dim else ():
        for name, p in module.named_parameters():
            if id(p) in seen or p.dim() != 2 or p.shape[-1] != obs_dim or "_hh" in name:
                continue
            seen.add(id(p))
            with torch.no_grad():
                p[:, obs_dim - int(width) :] = 0.0
            changed += 1
    if not changed:
        raise EpistrapError(
            f"agent.zero_features: no weight reads a {obs_dim}-wide input with {width} feature "
            "columns"
        )
    return changed
