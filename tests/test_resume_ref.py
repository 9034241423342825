"""``resume=`` takes what ``checkpoint=`` takes: a shipped agent's name, ``NAME@SEED`` (through
:func:`epistrap.paths.resolve_checkpoint`), or a path, passed through as given."""

from __future__ import annotations

import pytest

from epistrap.compose import compose_config
from epistrap.paths import family_seeds, reference_checkpoint
from epistrap.train import make_trainer, resume_path
from epistrap.utils import EpistrapError


def test_a_shipped_name_is_its_checkpoint():
    assert resume_path("nominal") == str(reference_checkpoint("nominal"))
    assert reference_checkpoint("nominal").is_file()


def test_name_at_its_default_seed_is_the_same_checkpoint():
    assert 1 in family_seeds("nominal")
    assert (
        resume_path("nominal@1") == resume_path("nominal") == str(reference_checkpoint("nominal"))
    )


def test_an_unshipped_seed_is_a_one_line_error_listing_the_shipped_seeds():
    seeds = family_seeds("nominal")
    assert 9 not in seeds
    with pytest.raises(EpistrapError) as e:
        resume_path("nominal@9")
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith("resume=nominal@9: ")
    assert f"shipped seeds of nominal: {', '.join(map(str, seeds))}" in msg


def test_make_trainer_fails_on_an_unshipped_seed_before_building_anything(tmp_path):
    with pytest.raises(EpistrapError, match=r"resume=nominal@9: no such seed"):
        make_trainer(compose_config("train", ["resume=nominal@9"]), tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_a_malformed_seed_is_a_one_line_error():
    with pytest.raises(EpistrapError, match=r"resume=nominal@x: expected NAME@SEED"):
        resume_path("nominal@x")


@pytest.mark.parametrize(
    "value",
    ["/nonexistent/run/checkpoint.pt", "runs/a/checkpoint.pt", "nominal@1.pt", "nominal/x.pt"],
)
def test_a_path_is_passed_through_as_given(value):
    assert resume_path(value) == value


def test_an_existing_file_named_like_a_ref_is_a_path(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "nominal@1").write_bytes(b"")
    assert resume_path("nominal@1") == "nominal@1"


@pytest.mark.parametrize("value", [None, ""])
def test_no_resume(value):
    assert resume_path(value) is None
