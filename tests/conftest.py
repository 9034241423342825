"""Session-wide test settings: evaluate's κ pre-training cache goes to a throw-away dir, never
~/.cache; one intra-op thread per test process (the tests' tensors are tiny: threads only add
start-up and contention, most of all under mutmut's parallel workers)."""

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # read when torch is first imported, after this file

import pytest  # noqa: E402


@pytest.fixture(autouse=True, scope="session")
def _kappa_cache_in_tmp(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("EPISTRAP_CACHE_DIR", str(tmp_path_factory.mktemp("epistrap_cache")))
    yield
    mp.undo()
