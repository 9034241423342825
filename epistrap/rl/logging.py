"""TorchRL loggers behind one small facade (csv default; tensorboard / wandb / mlflow)."""

from __future__ import annotations

import logging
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


def library_chatter_to_file(run_dir: Path, name: str = "torchrl") -> None:
    """TorchRL's INFO lines (spec checks, reader notes) go to ``run_dir/<name>.log``, not the
    terminal, where they would break the progress bar; its warnings still reach the terminal."""
    log = logging.getLogger(name)
    for h in log.handlers:
        if type(h) is logging.StreamHandler:
            h.setLevel(logging.WARNING)
    path = (Path(run_dir) / f"{name}.log").resolve()
    if not any(isinstance(h, logging.FileHandler) and h.baseFilename == str(path)
               for h in log.handlers):  # fmt: skip
        path.parent.mkdir(parents=True, exist_ok=True)
        fh = logging.FileHandler(path)
        fh.setFormatter(logging.Formatter("%(asctime)s [%(name)s][%(levelname)s] %(message)s"))
        log.addHandler(fh)
