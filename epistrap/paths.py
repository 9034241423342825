"""Where the Hydra conf tree and shipped assets live (relative to the package, not the cwd), and
the shipped reference agents by name (``checkpoint=nominal|robust_single|robust_joint|adaptive``)
and by name and training seed (``checkpoint=robust_single@1``; issue #23).

Seed layout. A *family* is a shipped agent name (:data:`AGENTS`). Its folder
``epistrap/assets/<folder>/`` is the family's *default seed*: the ``seed`` key of that folder's
``summary.json`` (nominal was trained with seed 1, the others with seed 0). Another training seed
``S`` of the family ships as ``epistrap/assets/<folder>_s<S>/`` with the same files
(``checkpoint.pt``, ``summary.json``, ``regime/calibrated.yaml``, logs), e.g.
``walker2d_robust_single_s1/``; it is shipped when its ``checkpoint.pt`` is there. ``S`` is
written without leading zeros; a ``_s<S>`` folder of the default seed is ignored (the plain
folder is that seed).

Agent ids (the ``agent`` column of episodes.csv and every analysis CSV): ``NAME`` for the default
seed (``NAME@<default>`` resolves to ``NAME``, so old files stay valid), ``NAME@SEED`` for another
seed, ``ckpt-<8 hex of sha1>`` for an unnamed checkpoint file. :func:`family_of` maps an id back
to ``(family, seed)`` so analysis can group an ``agent`` column by family.
"""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent

#: shipped agent name -> folder under epistrap/assets/ (checkpoint, config, logs, calibration)
AGENTS = {
    "nominal": "walker2d_lstm_ppo",
    "robust_single": "walker2d_robust_single",
    "robust_joint": "walker2d_robust_joint",
    "adaptive": "walker2d_adaptive",
    "belief_agent": "walker2d_belief_agent",  # reads the belief's posterior (#21)
    "belief_finetune": "walker2d_belief_finetune",  # robust_single fine-tuned onto it (#21)
    "belief_rma": "walker2d_belief_rma",  # RMA's two phases: true θ, then the belief (#21)
    # RMA from scratch, feature weights zero at the start, then the belief (#21, seventh design)
    "belief_rma_zero": "walker2d_belief_rma_zero",
    # a gait formed under the gear drop, masks and delays, widened with its own actions as
    # anchors, the checkpoint with the best worst single half (#36, select: halves)
    "robust_gait": "walker2d_robust_gait",
}
DEFAULT_AGENT = "nominal"
REFERENCE_AGENT = AGENTS[DEFAULT_AGENT]
#: ``NAME@SEED``: a family and a training seed
SEED_SEP = "@"
_SEED = re.compile(r"0|[1-9][0-9]*")


def conf_dir() -> Path:
    """The conf/ tree: beside the package in a source checkout (editable install), or packaged
    as ``epistrap/conf`` in a wheel."""
    for cand in (PACKAGE_DIR.parent / "conf", PACKAGE_DIR / "conf"):
        if (cand / "train.yaml").is_file():
            return cand
    raise FileNotFoundError(f"epistrap conf/ tree not found next to {PACKAGE_DIR}")


def assets_dir() -> Path:
    return PACKAGE_DIR / "assets"


def split_agent(agent: str) -> tuple[str, int | None]:
    """``"NAME@SEED"`` -> ``(NAME, SEED)``; anything else -> ``(agent, None)``. Syntax only:
    the name need not be shipped (an ``agent_label`` may be ``myrecipe@2``)."""
    name, sep, seed = str(agent).rpartition(SEED_SEP)
    if sep and name and _SEED.fullmatch(seed):
        return name, int(seed)
    return str(agent), None


def default_seed(name: str) -> int | None:
    """Training seed of a family's plain folder (its summary.json ``seed``); None if unknown."""
    try:
        seed = json.loads((assets_dir() / AGENTS[name] / "summary.json").read_text()).get("seed")
    except (OSError, ValueError, AttributeError):
        return None
    return int(seed) if isinstance(seed, int) and not isinstance(seed, bool) else None


def agent_dir(name: str) -> Path:
    """Asset folder of ``NAME`` or ``NAME@SEED`` (``<folder>_s<SEED>``, whether shipped or not).
    KeyError for a name outside :data:`AGENTS`."""
    family, seed = split_agent(name)
    if seed is None or seed == default_seed(family):
        return assets_dir() / AGENTS[family]
    return assets_dir() / f"{AGENTS[family]}_s{seed}"


def reference_checkpoint(name: str = DEFAULT_AGENT) -> Path:
    return agent_dir(name) / "checkpoint.pt"


def shipped_agents() -> list:
    """Shipped family names (default seeds), in :data:`AGENTS` order."""
    return [n for n in AGENTS if reference_checkpoint(n).is_file()]


def family_seeds(name: str) -> list[int]:
    """Training seeds of family ``name`` shipped in this install, ascending: the default seed
    (when its checkpoint and summary.json seed are there) and every ``<folder>_s<S>/`` with a
    checkpoint.pt. KeyError for a name outside :data:`AGENTS`."""
    folder, default = AGENTS[name], default_seed(name)
    seeds = set()
    if default is not None and reference_checkpoint(name).is_file():
        seeds.add(default)
    for d in assets_dir().glob(f"{folder}_s*"):
        suffix = d.name[len(folder) + 2 :]
        if _SEED.fullmatch(suffix) and int(suffix) != default and (d / "checkpoint.pt").is_file():
            seeds.add(int(suffix))
    return sorted(seeds)


def agent_id(name: str, seed: int | None = None) -> str:
    """The id a shipped family's seed is written as: ``NAME`` for the default seed (or
    ``seed=None``), else ``NAME@SEED``."""
    return name if seed is None or seed == default_seed(name) else f"{name}{SEED_SEP}{seed}"


def shipped_agent_ids() -> list[str]:
    """Every shipped agent id: each family's default seed, then its other seeds ascending."""
    return [agent_id(n, s) for n in AGENTS for s in family_seeds(n)] or shipped_agents()


def family_of(agent: str) -> tuple[str, int | None]:
    """``agent`` column value -> ``(family, training seed)``: ``NAME@SEED`` -> ``(NAME, SEED)``;
    a shipped name -> ``(NAME, its default seed)``; anything else (``ckpt-1a2b3c4d``, a label)
    is its own family with seed None."""
    family, seed = split_agent(agent)
    if seed is None and family in AGENTS:
        return family, default_seed(family)
    return family, seed


def is_agent_ref(value) -> bool:
    """Whether ``value`` names a shipped family (``NAME``, or ``NAME@...`` that does not look
    like a path: no ``/``, no ``.pt`` suffix, no such file), the test ``resume=`` and
    ``checkpoint=`` values take to :func:`resolve_checkpoint` as a name rather than a path."""
    value = str(value)
    name, sep, _ = value.partition(SEED_SEP)
    if name not in AGENTS:
        return False
    return not sep or ("/" not in value and not value.endswith(".pt") and not Path(value).exists())


def _resolve_shipped(value: str) -> tuple[Path, str]:
    from epistrap.utils import EpistrapError

    name, sep, raw_seed = value.partition(SEED_SEP)
    seed = None
    if sep:
        if not _SEED.fullmatch(raw_seed):
            raise EpistrapError(
                f"checkpoint={value}: expected NAME{SEED_SEP}SEED with a non-negative integer seed"
            )
        seed = int(raw_seed)
    aid = agent_id(name, seed)
    path = reference_checkpoint(aid)
    if path.is_file():
        return path, aid
    if aid == name or not (family_seeds(name) or name in shipped_agents()):
        raise EpistrapError(
            f"checkpoint={value}: that agent is not shipped in this install "
            f"(shipped: {', '.join(shipped_agents())})"
        )
    seeds = ", ".join(map(str, family_seeds(name))) or "none"
    raise EpistrapError(f"checkpoint={value}: no such seed (shipped seeds of {name}: {seeds})")


def resolve_checkpoint(value: str | None) -> tuple[Path, str]:
    """``checkpoint=`` value -> (path, agent id). None -> the default agent; a shipped name or
    ``NAME@SEED`` -> its checkpoint (id per the module docstring; an unshipped seed is a
    one-line error listing the shipped ones); anything with a path separator or a ``.pt``
    suffix -> that file, identified by ``ckpt-<first 8 hex of its sha1>`` unless it is a
    shipped agent's checkpoint. Another bare word is a one-line error listing the names."""
    from epistrap.utils import EpistrapError

    value = DEFAULT_AGENT if value in (None, "") else str(value)
    if is_agent_ref(value):
        return _resolve_shipped(value)
    path = Path(value).expanduser()
    if path.is_dir():  # a run dir: its checkpoint
        path = path / "checkpoint.pt"
    for aid in shipped_agent_ids():  # a shipped agent given by its path keeps its id
        if path.exists() and path.resolve() == reference_checkpoint(aid).resolve():
            return path, aid
    if "/" not in value and path.suffix != ".pt" and not path.exists():
        raise EpistrapError(
            f"checkpoint={value!r}: not a shipped agent ({', '.join(shipped_agents())}) "
            "nor a checkpoint path"
        )
    return path, checkpoint_id(path)


def file_sha1(path: Path) -> str:
    """Hex sha1 of a file's bytes (agent ids, the κ pre-training cache key)."""
    return hashlib.sha1(Path(path).read_bytes()).hexdigest()


def checkpoint_id(path: Path) -> str:
    """Short content hash of an unnamed checkpoint (``ckpt-`` + 8 hex), '?' if unreadable."""
    try:
        return f"ckpt-{file_sha1(path)[:8]}"
    except OSError:
        return "ckpt-?"
