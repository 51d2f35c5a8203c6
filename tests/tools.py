"""The outside tools some tests need (Chromium for the browser tests, TeX for the LaTeX test), and
whether this machine has them. ``tests/conftest.py`` skips a test whose tool is missing, with the
reason, unless ``CI=true`` (CI installs both, so there a missing tool fails the run);
``python -m tests.tools`` prints the passes that will be skipped, as ``bin/test`` shows them."""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

CHROMIUM = Path("/usr/bin/chromium")  # Debian's; Playwright cannot download a browser here


def _tex_missing() -> str | None:
    if shutil.which("pdflatex") is None or shutil.which("kpsewhich") is None:
        return "no pdflatex (apt-get install texlive-latex-base texlive-latex-recommended)"
    if subprocess.run(["kpsewhich", "booktabs.sty"], capture_output=True).returncode != 0:
        return "no booktabs.sty (apt-get install texlive-latex-recommended)"
    return None


def missing() -> dict[str, str]:
    """Marker -> why the tests with that marker cannot run on this machine (empty: all can)."""
    why = {}
    if not os.access(CHROMIUM, os.X_OK):
        why["browser"] = f"no Chromium at {CHROMIUM} (apt-get install chromium)"
    tex = _tex_missing()
    if tex:
        why["tex"] = tex
    return why


def required() -> bool:
    """Under CI every tool is required: a missing one fails its tests instead of skipping them."""
    return os.environ.get("CI", "").lower() == "true"


if __name__ == "__main__":
    if not required():
        for marker, reason in missing().items():
            print(f"bin/test: the {marker} tests are SKIPPED: {reason}.")
