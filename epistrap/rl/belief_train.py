"""``epistrap train-belief``: collect episodes under the prior, fit the belief, write and
(``ship=true``) ship it (paper Sec. 5.1–5.3).

Run dir: ``data.npz`` (the episodes, reused by a rerun or ``resume=`` with the same data
config), ``train_state.pt`` (every ``belief.checkpoint_every`` updates; ``resume=RUN_DIR``
continues from it), ``belief_log.csv`` (the learning curve), ``belief.pt`` (the belief),
``belief_config.yaml``, ``summary.json``. ``ship=true`` copies belief.pt, the config, the log
and the summary into ``epistrap/assets/<name>_belief/`` in one rename.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import torch
from omegaconf import OmegaConf

from epistrap.belief.api import BELIEFS, CHECKPOINT, belief_dir
from epistrap.belief.data import RANDOM, load_data, save_data
from epistrap.belief.features import FeatureSpec
from epistrap.belief.fit import BeliefFitter
from epistrap.belief.model import BeliefNet, save_belief
from epistrap.belief.spec import BeliefSpec, check_heads, spec_from_prior
from epistrap.rl.belief_data import collect
from epistrap.utils import EpistrapError, atomic_torch_save, atomic_write_text

POSITIVE = (
    "nominal_width",
    "nominal_epochs",
    "data_steps",
    "envs",
    "hidden",
    "scale_components",
    "epochs",
    "batch_episodes",
    "chunk",
    "checkpoint_every",
    "eval_every",
)
SPEC_KEYS = ("obs_dim", "act_dim", "env_id", "dyn_kinds", "obs_kinds", "max_delay")
SHIPPED_FILES = (CHECKPOINT, "belief_log.csv", "belief_config.yaml", "summary.json")


def prior_of(cfg):
    """p(θ): ``+randomize=NAME`` when given, else ``belief.prior``."""
    return cfg.randomize if cfg.get("randomize") is not None else cfg.belief.prior


def check_config(cfg) -> None:
    """One-line errors before anything is written."""
    from epistrap.envs.randomize import validate_randomize
    from epistrap.paths import AGENTS, family_seeds, split_agent

    b = cfg.belief
    if b.name == "none":
        raise EpistrapError("belief=none: nothing to train (e.g. belief=walker2d)")
    check_heads(b.heads)
    for key in POSITIVE:
        if int(b[key]) < 1:
            raise EpistrapError(f"belief.{key}={b[key]}: must be >= 1")
    if int(b.action_lags) < 0 or not 0.0 <= float(b.val_frac) < 1.0:
        raise EpistrapError(
            f"belief.action_lags={b.action_lags} / val_frac={b.val_frac}: "
            "need action_lags >= 0 and 0 <= val_frac < 1"
        )
    if b.residuals and (int(b.action_lags) < 1 or not b.delta_features):
        raise EpistrapError(
            f"belief.residuals=true needs delta_features=true and action_lags >= 1 "
            f"(got {b.delta_features}, {b.action_lags})"
        )
    for i, p in enumerate(b.policies):
        family, seed = split_agent(p.name)  # NAME@SEED: another shipped training seed
        shipped = family in AGENTS and (seed is None or seed in family_seeds(family))
        if not (shipped or p.name == RANDOM) or float(p.weight) <= 0:
            raise EpistrapError(
                f"belief.policies.{i}: {p.name!r} weight {p.weight} (a shipped "
                f"agent, {', '.join(AGENTS)}[@SEED], or {RANDOM}, with weight > 0)"
            )
    if any(float(x) < 0 for x in b.action_noise):
        raise EpistrapError(f"belief.action_noise={list(b.action_noise)}: stds must be >= 0")
    if cfg.ship and b.name not in BELIEFS:
        raise EpistrapError(
            f"ship=true: belief.name={b.name!r} is not a shipped belief name ({', '.join(BELIEFS)})"
        )
    try:
        validate_randomize(prior_of(cfg), cfg.env)
    except EpistrapError as e:  # the same message, naming the key it came from
        if cfg.get("randomize") is not None:
            raise
        raise EpistrapError(str(e).replace("randomize.", "belief.prior.")) from None


def make_spec(cfg) -> BeliefSpec:
    from epistrap.belief.targets import nominal_of
    from epistrap.envs.make import make_base_env

    env = make_base_env(cfg.env)
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    spec = spec_from_prior(
        prior_of(cfg), cfg.env, obs_dim, act_dim, cfg.belief.heads, nominal_of(env)
    )
    return spec


def data_key(cfg) -> str:
    """Hash of everything the collected episodes depend on."""
    b = cfg.belief
    parts = {
        "prior": OmegaConf.to_container(prior_of(cfg), resolve=True),
        "env": OmegaConf.to_container(cfg.env, resolve=True),
        "policies": OmegaConf.to_container(b.policies, resolve=True),
        "noise": list(b.action_noise),
        "steps": int(b.data_steps),
        "envs": int(b.envs),
        "seed": int(cfg.seed),
    }
    return hashlib.sha1(json.dumps(parts, sort_keys=True).encode()).hexdigest()[:16]


def _check_data_spec(src, have: dict, spec: BeliefSpec) -> None:
    want = spec.to_dict()
    for k in SPEC_KEYS:
        if list(have[k]) != list(want[k]) if isinstance(want[k], tuple) else have[k] != want[k]:
            raise EpistrapError(
                f"data={src}: collected with {k}={have[k]}, this belief has {k}={want[k]}"
            )


def get_data(cfg, run_dir: Path, spec: BeliefSpec, source: Path | None) -> tuple[dict, str]:
    """(data, where it came from): ``data=`` / the resumed run's / this run dir's (same key),
    else collected now and saved to ``run_dir/data.npz``."""
    key = data_key(cfg)
    here = run_dir / "data.npz"
    src = Path(cfg.data) if cfg.get("data") else source
    if src is not None:
        src = src / "data.npz" if src.is_dir() else src
        if not src.is_file():
            raise EpistrapError(f"data={src}: no such data.npz")
        data, have, _ = load_data(src)
        _check_data_spec(src, have, spec)
        return data, str(src)
    if here.is_file():
        data, have, k = load_data(here)
        if k == key:
            _check_data_spec(here, have, spec)
            return data, str(here)
    data = collect(cfg.belief, prior_of(cfg), cfg.env, spec, int(cfg.seed), bool(cfg.progress))
    save_data(data, here, spec, key)
    return data, str(here)


def build_net(cfg, spec: BeliefSpec) -> BeliefNet:
    b = cfg.belief
    fs = FeatureSpec(
        spec.obs_dim, spec.act_dim, int(b.action_lags), bool(b.delta_features), bool(b.zero_flags)
    )
    return BeliefNet(
        spec,
        fs,
        int(b.hidden),
        int(b.scale_components),
        bool(b.residuals),
        int(b.nominal_width),
        bool(b.nominal_masks),
    )


def resume_state(value) -> tuple[dict | None, Path | None]:
    """``resume=`` (a run dir or its train_state.pt) -> (saved state, its run dir)."""
    if not value:
        return None, None
    path = Path(str(value)).expanduser()
    path = path / "train_state.pt" if path.is_dir() else path
    if not path.is_file():
        raise EpistrapError(f"resume={value}: no train_state.pt there")
    return torch.load(path, map_location="cpu", weights_only=False), path.parent


def _check_resume(state: dict, net: BeliefNet, value) -> None:
    mine = {"spec": net.spec.to_dict(), "features": net.fs.to_dict(), "model": net.describe()}
    for k, v in mine.items():
        if json.dumps(state[k], sort_keys=True, default=list) != json.dumps(
            v, sort_keys=True, default=list
        ):
            raise EpistrapError(f"resume={value}: saved with another belief {k} ({state[k]})")


def write_outputs(cfg, run_dir: Path, fitter: BeliefFitter, data_src: str) -> dict:
    import pandas as pd

    from epistrap.utils import atomic_write_csv

    best = fitter.best if cfg.belief.select_best else None
    last = next(r for r in fitter.log if r["step"] == best["step"]) if best else fitter.log[-1]
    summary = {
        "belief": cfg.belief.name,
        "env": cfg.env.gym_id,
        "seed": int(cfg.seed),
        "rows": int(len(fitter.rows["x"])),
        "episodes": int(len(fitter.lens)),
        "updates": fitter.update,
        "epochs": fitter.epoch,
        "wall_s": round(fitter.wall, 1),
        "data": data_src,
        "nominal_mse": fitter.nominal_mse,
        **{k: last[k] for k in last if k.startswith("val_")},
    }
    if cfg.belief.select_best and fitter.best is not None:  # the best logged step's weights
        fitter.net.load_state_dict(fitter.best["net"])
        summary["selected_step"] = fitter.best["step"]
        summary["selected_val_nll"] = fitter.best["val_nll"]
    atomic_write_csv(pd.DataFrame(fitter.log), run_dir / "belief_log.csv")
    atomic_write_text(run_dir / "belief_config.yaml", OmegaConf.to_yaml(cfg, resolve=True))
    atomic_write_text(run_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    extra = {"config": OmegaConf.to_container(cfg, resolve=True), "trained": summary}
    save_belief(fitter.net, run_dir / CHECKPOINT, extra)
    return summary


def ship_belief(run_dir: Path, name: str) -> Path:
    """Copy the shipped files of ``run_dir`` to ``epistrap/assets/<folder>/`` in one rename."""
    dest = belief_dir(name)
    tmp, old = dest.with_name(f".{dest.name}.tmp"), dest.with_name(f".{dest.name}.old")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    for f in SHIPPED_FILES:
        shutil.copy2(run_dir / f, tmp / f)
    if dest.exists():
        shutil.rmtree(old, ignore_errors=True)
        dest.rename(old)
    tmp.rename(dest)
    shutil.rmtree(old, ignore_errors=True)
    return dest


def train_belief(cfg, run_dir: Path) -> dict:
    """The whole command: check, collect (or reuse) data, fit (or resume), write, ship."""
    run_dir = Path(run_dir)
    check_config(cfg)
    state, source = resume_state(cfg.get("resume"))
    torch.set_num_threads(max(1, int(cfg.belief.torch_threads)))
    torch.manual_seed(int(cfg.seed))
    spec = make_spec(cfg)
    net = build_net(cfg, spec)
    if state is not None:
        _check_resume(state, net, cfg.resume)
    data, data_src = get_data(cfg, run_dir, spec, source)
    fitter = BeliefFitter(net, data, cfg.belief, int(cfg.seed), fresh=state is None)
    if state is not None:
        fitter.load_state_dict(state["fitter"])

    def checkpoint(f: BeliefFitter) -> None:
        import pandas as pd

        from epistrap.utils import atomic_write_csv

        saved = {
            "fitter": f.state_dict(),
            "spec": spec.to_dict(),
            "features": net.fs.to_dict(),
            "model": net.describe(),
        }
        atomic_torch_save(saved, run_dir / "train_state.pt")
        if f.log:
            atomic_write_csv(pd.DataFrame(f.log), run_dir / "belief_log.csv")

    fitter.run(bool(cfg.progress), checkpoint)
    summary = write_outputs(cfg, run_dir, fitter, data_src)
    if cfg.ship:
        summary["shipped"] = str(ship_belief(run_dir, cfg.belief.name))
    return summary
