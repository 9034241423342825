"""TorchRL loggers behind one small facade (csv default; tensorboard / wandb / mlflow)."""

from __future__ import annotations

from pathlib import Path

from epistrap.utils import EpistrapError

BACKENDS = ("csv", "tensorboard", "wandb", "mlflow")


class RunLogger:
    def __init__(self, logger):
        self._logger = logger

    def log(self, row: dict, step: int) -> None:
        for k, v in row.items():
            if isinstance(v, (int, float)) and v == v:
                self._logger.log_scalar(k, float(v), step=step)

    def close(self) -> None:
        exp = getattr(self._logger, "experiment", None)
        for name in ("flush", "close", "finish"):
            fn = getattr(exp, name, None)
            if callable(fn):
                try:
                    fn()
                except Exception:
                    pass


def make_logger(logger_cfg, run_dir: Path) -> RunLogger:
    from torchrl.record.loggers import get_logger

    backend = logger_cfg.backend
    if backend not in BACKENDS:
        raise EpistrapError(f"logger.backend={backend!r}: expected one of {', '.join(BACKENDS)}")
    kwargs = {}
    if backend == "wandb":
        kwargs = {"project": logger_cfg.project}
    try:
        return RunLogger(
            get_logger(
                backend,
                logger_name=str(run_dir / "torchrl_logs"),
                experiment_name="train",
                **kwargs,
            )
        )
    except ImportError as e:
        raise EpistrapError(f"logger.backend={backend!r} needs an extra package: {e}") from None
