"""Get the REBL-Pepper dataset: download the public GitHub repository, or copy a local one, and
verify it (the expected files, row counts and a full validation by :func:`load_rebl`).

The dataset is CC BY 4.0 by Marmpena et al., github.com/minamar/rebl-pepper-data; it is not
part of this project. The copy is made in a temporary directory next to ``dest`` and moved into
place only when it verifies, so a failed fetch leaves nothing half-written.
"""
from __future__ import annotations

import io
import shutil
import tempfile
import zipfile
from pathlib import Path

import pandas as pd

from generator.dataset import DATA_FILE, LABELS_FILE, DatasetError, load_rebl

REPOSITORY = "minamar/rebl-pepper-data"
ZIP_URL = f"https://github.com/{REPOSITORY}/archive/refs/heads/master.zip"
# Files (relative to the dataset root) and their data rows, as the dataset's README states.
EXPECTED_ROWS = {DATA_FILE: 5074, LABELS_FILE: 36, Path("original_animations") / "labels_augmented.csv": 72}
EXPECTED_DIRS = ("original_animations", "generated_animations", "executable_animations")


class FetchError(RuntimeError):
    """The dataset could not be downloaded, or what arrived is not the REBL-Pepper dataset."""


def verify_rebl(root: str | Path) -> dict[str, int]:
    """Check the layout and row counts and validate the recordings; returns rows per file."""
    root = Path(root)
    for name in EXPECTED_DIRS:
        if not (root / name).is_dir():
            raise FetchError(f"{root}: missing directory {name}/ (expected the REBL-Pepper layout)")
    counts = {}
    for rel, expected in EXPECTED_ROWS.items():
        path = root / rel
        if not path.is_file():
            raise FetchError(f"{path}: missing file")
        rows = len(pd.read_csv(path))
        if rows != expected:
            raise FetchError(f"{path}: {rows} data rows, expected {expected}")
        counts[str(rel)] = rows
    try:
        dataset = load_rebl(root)
    except DatasetError as exc:
        raise FetchError(str(exc)) from None
    if len(dataset.animation_ids) != 36:
        raise FetchError(f"{root / DATA_FILE}: {len(dataset.animation_ids)} animations, expected 36")
    return counts


def _download(url: str, timeout: float, progress: bool = True) -> bytes:
    """The body at ``url``, read in chunks behind a progress bar (bytes; the total when the server
    sends a length)."""
    import requests

    from generator.progress import progress_bar

    try:
        with requests.get(url, timeout=timeout, stream=True) as response:
            response.raise_for_status()
            total = int(response.headers.get("content-length") or 0) or None
            body = io.BytesIO()
            with progress_bar(total=total, unit="B", unit_scale=True, desc="REBL-Pepper", disable=not progress) as bar:
                for chunk in response.iter_content(chunk_size=1 << 16):
                    body.write(chunk)
                    bar.update(len(chunk))
    except requests.RequestException as exc:
        raise FetchError(f"cannot download {url}: {exc}") from None
    return body.getvalue()


def _install(staged: Path, dest: Path) -> Path:
    verify_rebl(staged)
    shutil.move(str(staged), str(dest))
    return dest


def fetch_rebl(dest: str | Path, source: str | Path | None = None, url: str = ZIP_URL,
               timeout: float = 60.0, progress: bool = True) -> Path:
    """Put a verified copy of REBL-Pepper at ``dest``: copied from ``source`` (a local copy) or
    downloaded from GitHub as a zip (with a progress bar unless ``progress`` is false). Returns
    ``dest``; raises :class:`FetchError`."""
    dest = Path(dest).resolve()
    if dest.exists():
        raise FetchError(f"{dest}: already exists; remove it or choose another --dest")
    dest.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=dest.parent, prefix=".rebl-") as tmp:
        staged = Path(tmp) / "rebl-pepper-data"
        if source is not None:
            source = Path(source)
            if not source.is_dir():
                raise FetchError(f"{source}: no such directory")
            verify_rebl(source)
            shutil.copytree(source, staged)
        else:
            try:
                archive = zipfile.ZipFile(io.BytesIO(_download(url, timeout, progress)))
                archive.extractall(tmp)
            except zipfile.BadZipFile as exc:
                raise FetchError(f"{url}: not a zip archive ({exc})") from None
            tops = [p for p in Path(tmp).iterdir() if p.is_dir()]
            if len(tops) != 1:
                raise FetchError(f"{url}: expected one top-level directory in the archive, found {len(tops)}")
            tops[0].rename(staged)
        return _install(staged, dest)
