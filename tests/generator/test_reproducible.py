"""The committed checkpoint is the study's stimulus source: its library is the same, byte for
byte, on any machine (float64 decode rounded to float32), and its hash is pinned here."""
from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

from generator.library import build_library, index_csv

ROOT = Path(__file__).resolve().parents[2]
# SHA-256 of index.csv of `generate_library` from fixtures/cvae_rebl.pt (paper's steps): it holds
# every animation's frames' SHA-256 and the checkpoint's. Changes only with the checkpoint or
# the sampling code, never with the machine.
LIBRARY_INDEX_SHA256 = "acf27ab3009b4735bd7f21aae20f9cc790b280ec52c59fa64f0d1186b3eaef08"

_HASH = ("import hashlib; from generator.library import build_library, index_csv; "
         "print(hashlib.sha256(index_csv(build_library()).encode()).hexdigest())")


@pytest.fixture(scope="module")
def committed_index() -> str:
    return index_csv(build_library())


def test_the_committed_checkpoints_library_has_the_pinned_hash(committed_index):
    """generate_library from the committed checkpoint gives the pinned library, frame for frame."""
    assert hashlib.sha256(committed_index.encode()).hexdigest() == LIBRARY_INDEX_SHA256


@pytest.mark.parametrize("kernels", [
    {"ATEN_CPU_CAPABILITY": "default", "MKL_ENABLE_INSTRUCTIONS": "SSE4_2"},
    {"ATEN_CPU_CAPABILITY": "avx2", "MKL_ENABLE_INSTRUCTIONS": "AVX2"},
], ids=["sse4.2", "avx2"])
def test_other_cpu_kernels_give_the_same_library(kernels):
    """With torch's and MKL's kernels for another CPU (SSE4.2 or AVX2 instead of this machine's),
    the library is byte-identical: as another machine would build it. (In float32 the SSE4.2
    kernels gave another library.)"""
    env = {**os.environ, **kernels, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, "-c", _HASH], env=env, cwd=ROOT, capture_output=True, text=True,
                         timeout=600, check=True)
    assert out.stdout.strip() == LIBRARY_INDEX_SHA256
