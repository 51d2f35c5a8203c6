"""generator.fetch and ``manage.py fetch_rebl``: getting a verified copy of REBL-Pepper (local path only)."""
from __future__ import annotations

import shutil

import pytest
from django.core.management import CommandError, call_command

from generator.fetch import FetchError, fetch_rebl, verify_rebl


def test_verify_the_shared_copy(rebl_dir):
    """The shared dataset has the expected files and row counts."""
    counts = verify_rebl(rebl_dir)
    assert counts["original_animations/data_raw.csv"] == 5074
    assert counts["original_animations/labels_raw.csv"] == 36


def test_fetch_from_local_copy(rebl_dir, tmp_path):
    """fetch_rebl --from copies a verified dataset to --dest."""
    dest = tmp_path / "rebl"
    call_command("fetch_rebl", source=str(rebl_dir), dest=str(dest), verbosity=0)
    assert (dest / "original_animations" / "data_raw.csv").read_bytes() == \
        (rebl_dir / "original_animations" / "data_raw.csv").read_bytes()
    with pytest.raises(CommandError, match="already exists"):
        call_command("fetch_rebl", source=str(rebl_dir), dest=str(dest), verbosity=0)


def test_incomplete_copy_leaves_nothing(rebl_dir, tmp_path):
    """A copy missing a file is refused and nothing is written at the destination."""
    bad = tmp_path / "bad"
    shutil.copytree(rebl_dir / "original_animations", bad / "original_animations")
    (bad / "generated_animations").mkdir()
    (bad / "executable_animations").mkdir()
    (bad / "original_animations" / "labels_augmented.csv").unlink()
    with pytest.raises(FetchError, match="labels_augmented.csv: missing file"):
        fetch_rebl(tmp_path / "out", source=bad)
    assert not (tmp_path / "out").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["bad"]
