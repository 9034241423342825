"""Session-wide test settings: evaluate's κ pre-training cache goes to a throw-away dir, never ~/.cache."""

import pytest


@pytest.fixture(autouse=True, scope="session")
def _kappa_cache_in_tmp(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("EPISTRAP_CACHE_DIR", str(tmp_path_factory.mktemp("epistrap_cache")))
    yield
    mp.undo()
