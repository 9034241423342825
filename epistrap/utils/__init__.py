"""Small shared helpers: one-line user errors and atomic file writes."""

from epistrap.utils.errors import EpistrapError
from epistrap.utils.io import (
    atomic_torch_save,
    atomic_write_bytes,
    atomic_write_csv,
    atomic_write_text,
    read_run_csv,
)

__all__ = [
    "EpistrapError",
    "atomic_write_bytes",
    "atomic_write_text",
    "atomic_torch_save",
    "atomic_write_csv",
    "read_run_csv",
]
