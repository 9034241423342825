"""The belief's training data as arrays (paper Sec. 5.3): rows of all episodes back to back
(:data:`ROW_FIELDS`, :data:`EPISODE_FIELDS`), saved as ``data.npz``. Collecting it by driving
policies under the prior is :mod:`epistrap.rl.belief_data` (next to the trainers that drive
policies); this module is the format both sides and the fit read.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from epistrap.belief.spec import BeliefSpec
from epistrap.belief.targets import row_targets

#: per row: o_t, a_t (sent after o_t; 0 on an episode's last row), θ of the transition into o_t,
#: observation kind and hidden dims of o_t
ROW_FIELDS = ("obs", "act", "theta", "obs_kind", "hidden")
EPISODE_FIELDS = (
    "ep_start",
    "ep_len",
    "ep_env",
    "ep_episode",
    "ep_policy",
    "ep_noise",
    "ep_onset",
    "ep_observation",
    "ep_dynamics",
)
RANDOM = "random"


class Episode:
    """One episode's rows as they are collected."""

    def __init__(self, meta: dict):
        self.meta = meta
        self.rows: dict[str, list] = {k: [] for k in ROW_FIELDS}

    def add(self, obs, privileged: dict, spec: BeliefSpec, first: bool) -> None:
        tg = row_targets(privileged, spec, first)
        self.rows["obs"].append(np.asarray(obs, dtype=np.float32))
        self.rows["theta"].append(tg["theta"].astype(np.float32))
        self.rows["obs_kind"].append(tg["obs_kind"])
        self.rows["hidden"].append(tg["hidden"])

    def arrays(self, act_dim: int) -> dict[str, np.ndarray]:
        act = self.rows["act"] + [np.zeros(act_dim, dtype=np.float32)]
        out = {k: np.stack(v) for k, v in self.rows.items() if k != "act"}
        out["act"] = np.stack(act).astype(np.float32)
        out["obs_kind"] = out["obs_kind"].astype(np.int8)
        return out


def pack(episodes: list[dict], metas: list[dict]) -> dict[str, np.ndarray]:
    """Episodes (dicts of row arrays) and their metadata -> one data dict."""
    lens = np.array([len(e["obs"]) for e in episodes], dtype=np.int64)
    data = {k: np.concatenate([e[k] for e in episodes]) for k in ROW_FIELDS}
    data["ep_len"] = lens
    data["ep_start"] = np.concatenate([[0], np.cumsum(lens)[:-1]]).astype(np.int64)
    for k in EPISODE_FIELDS[2:]:
        data[k] = np.asarray([m[k[3:]] for m in metas])
    return data


def save_data(data: dict, path: Path, spec: BeliefSpec, key: str) -> None:
    import json

    from epistrap.utils.io import _atomic

    extra = {"spec_json": np.asarray(json.dumps(spec.to_dict())), "key": np.asarray(key)}

    def write(tmp: str) -> None:
        with open(tmp, "wb") as f:  # a file object: numpy adds no .npz suffix
            np.savez_compressed(f, **data, **extra)

    _atomic(Path(path), write)


def load_data(path: Path) -> tuple[dict[str, np.ndarray], dict, str]:
    """(data, spec dict, key) of a ``data.npz``."""
    import json

    with np.load(path, allow_pickle=False) as z:
        data = {k: z[k] for k in z.files if k not in ("spec_json", "key")}
        return data, json.loads(str(z["spec_json"])), str(z["key"])
