"""``hydra/launcher=batched``: long-lived workers (one per core) that each evaluate their share
of a sweep's jobs a batch at a time, one policy call per step for a whole batch (the launcher
of every ``epistrap multirun`` sweep; see :mod:`epistrap.sweep.batched`)."""

# no `from __future__ import annotations`: Hydra's plugin scan runs this module outside
# sys.modules, where dataclasses cannot resolve string annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from hydra.core.config_store import ConfigStore
from hydra.core.utils import JobReturn
from hydra.plugins.launcher import Launcher
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig


@dataclass
class BatchedLauncherConf:
    _target_: str = "hydra_plugins.epistrap_batched_launcher.batched_launcher.BatchedLauncher"
    #: worker processes (-1: one per core); each is started once and keeps its imports
    n_jobs: int = -1
    #: jobs a worker rolls out together (their envs stepped in lockstep, one policy call; the
    #: more, the more episodes share_rows finds twice: 30 = one seed of the paper grid, ≈ 1.6 GB
    #: per worker at 8 episodes; lower it for many more episodes per job)
    batch_jobs: int = 30
    #: false: a worker still keeps its imports, but rolls its jobs out one by one (bit for
    #: bit the lone `epistrap evaluate` on every CPU)
    fuse: bool = True
    #: episodes that several jobs of a chunk simulate alike (same env, condition halves and
    #: episode seed, no DIS; e.g. C1 in every job of one seed) are simulated once and copied
    share_rows: bool = True


ConfigStore.instance().store(
    group="hydra/launcher", name="batched", node=BatchedLauncherConf, provider="epistrap"
)


class BatchedLauncher(Launcher):
    def __init__(self, n_jobs: int = -1, batch_jobs: int = 30, fuse: bool = True,
                 share_rows: bool = True) -> None:  # fmt: skip
        self.n_jobs, self.batch_jobs, self.fuse = int(n_jobs), int(batch_jobs), bool(fuse)
        self.share_rows = bool(share_rows)
        self.config: DictConfig | None = None
        self.task_function: TaskFunction | None = None
        self.hydra_context: HydraContext | None = None

    def setup(self, *, hydra_context: HydraContext, task_function: TaskFunction,
              config: DictConfig) -> None:  # fmt: skip
        self.config, self.task_function, self.hydra_context = config, task_function, hydra_context

    def launch(self, job_overrides: Sequence[Sequence[str]], initial_job_idx: int
               ) -> Sequence[JobReturn]:  # fmt: skip
        from epistrap.sweep.batched import launch

        return launch(self, job_overrides, initial_job_idx)  # type: ignore[return-value]

    def options(self) -> dict[str, Any]:
        return {"n_jobs": self.n_jobs, "batch_jobs": self.batch_jobs, "fuse": self.fuse,
                "share_rows": self.share_rows}  # fmt: skip
