"""The versions a run's numbers depend on, recorded in every ``summary.json``.

Walker2d is chaotic: the same checkpoint on the same episode seeds gives other episodes under
another MuJoCo release (its floats differ in the last bits and the episodes diverge), so a
result is reproducible only with the versions it was made with."""

from __future__ import annotations

from importlib import metadata

#: distributions whose release changes the simulated episodes or the policy's arithmetic
PACKAGES = ("mujoco", "gymnasium", "torch", "torchrl", "numpy")


def package_versions() -> dict[str, str | None]:
    """``{distribution: version}`` of :data:`PACKAGES` (None for one not installed)."""
    out: dict[str, str | None] = {}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out
