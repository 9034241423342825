"""agents/checkpoint.py: what a checkpoint must hold and how a bad one is refused (one line,
naming the file and the problem), without training anything (#13)."""

from __future__ import annotations

import pytest
import torch

from epistrap.policy.checkpoint import FORMAT, load_checkpoint, save_checkpoint
from epistrap.utils import EpistrapError

REQUIRED = {
    "actor": {"w": torch.ones(2)},
    "critic": {"w": torch.zeros(3)},
    "config": {"agent": {}},
    "frames": 1024,
    "obs_dim": 17,
}


def test_round_trip_marks_the_format_and_leaves_no_temporary_file(tmp_path):
    import numpy as np

    # numpy values (e.g. in a config or a log) need the full unpickler, not weights_only
    path = save_checkpoint(
        tmp_path / "run" / "checkpoint.pt", **REQUIRED, extra=[1, 2], stats=np.arange(3)
    )
    assert path == tmp_path / "run" / "checkpoint.pt"
    assert sorted(p.name for p in path.parent.iterdir()) == ["checkpoint.pt"]
    state = load_checkpoint(path)
    assert state["format"] == FORMAT == "epistrap.checkpoint.v1"
    assert state["frames"] == 1024 and state["obs_dim"] == 17 and state["extra"] == [1, 2]
    assert state["stats"].tolist() == [0, 1, 2]
    # exact: a saved and reloaded tensor keeps its bytes
    assert torch.equal(state["actor"]["w"], torch.ones(2))
    assert load_checkpoint(str(path))["critic"]["w"].shape == (3,)  # a str path works too


def test_load_expands_the_home_directory(tmp_path, monkeypatch):
    monkeypatch.setenv("HOME", str(tmp_path))
    save_checkpoint(tmp_path / "ck.pt", **REQUIRED)
    assert load_checkpoint("~/ck.pt")["frames"] == 1024


def _error(path) -> str:
    with pytest.raises(EpistrapError) as e:
        load_checkpoint(path)
    msg = str(e.value)
    assert "\n" not in msg and repr(str(path)) in msg
    return msg


def test_missing_unreadable_and_foreign_files_are_refused_in_one_line(tmp_path):
    assert _error(tmp_path / "nope.pt").endswith("does not exist")
    assert _error(tmp_path).endswith("does not exist")  # a directory is not a checkpoint
    (tmp_path / "junk.pt").write_bytes(b"not a torch file")
    assert _error(tmp_path / "junk.pt").endswith("is not a readable checkpoint (UnpicklingError)")
    torch.save([1, 2, 3], tmp_path / "list.pt")
    assert "is not an epistrap checkpoint (no 'epistrap.checkpoint.v1' marker)" in _error(
        tmp_path / "list.pt"
    )
    torch.save({**REQUIRED, "format": "other.v0"}, tmp_path / "other.pt")
    assert "no 'epistrap.checkpoint.v1' marker" in _error(tmp_path / "other.pt")
    torch.save(dict(REQUIRED), tmp_path / "unmarked.pt")
    assert "marker" in _error(tmp_path / "unmarked.pt")


@pytest.mark.parametrize("key", sorted(REQUIRED))
def test_every_required_entry_is_checked(tmp_path, key):
    state = {k: v for k, v in REQUIRED.items() if k != key}
    torch.save({**state, "format": FORMAT}, tmp_path / "ck.pt")
    assert _error(tmp_path / "ck.pt").endswith(f"lacks {key!r}")
