"""What ``quickstart`` costs on an existing database: wall time, CPU time and peak memory of
``python manage.py quickstart --no-serve`` when the stimuli and the committed checkpoint's
library version are stored already (it hashes the checkpoint file and imports no torch), beside
the same run with torch imported first (what it cost while the checkpoint's path and hasher
lived in a module that imports torch).

    python bench/quickstart_rerun.py [--runs 3]

Builds a scratch SQLite file with 36 designed and 216 generated stand-in stimuli of 2 frames
(the library version keyed by the committed checkpoint's SHA-256), then runs each variant
``--runs`` times in a fresh interpreter, alternating. Prints the median of each figure.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

FILL = """
import django
django.setup()
from django.core.management import call_command
call_command("migrate", verbosity=0)
from generator.checkpoint_file import DEFAULT_CHECKPOINT, file_sha256
from tests.study.factories import create_stimuli, test_library
create_stimuli(n_frames=2, n_designed=36, library=test_library(file_sha256(DEFAULT_CHECKPOINT)))
"""

RUN = """
import json, sys
if sys.argv[1] == "torch":
    import torch  # noqa: F401
import django
django.setup()
from django.core.management import call_command
call_command("quickstart", "--no-serve", "--links", "1", verbosity=0)
print(json.dumps({"torch": "torch" in sys.modules}))
"""


def run(code: str, arg: str, env: dict) -> dict:
    """One fresh interpreter: wall s, CPU s (user + system), peak RSS MB, and its JSON line."""
    start = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-c", code, arg], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    out, err = proc.stdout.read(), proc.stderr.read()
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"{arg} run failed:\n{err[-2000:]}")
    line = json.loads(out.strip().splitlines()[-1]) if out.strip() else {}
    return {"wall": wall, "cpu": usage.ru_utime + usage.ru_stime, "rss": usage.ru_maxrss / 1024, **line}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=3, help="runs of each variant (default 3)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        env = {k: v for k, v in os.environ.items() if k != "DATABASE_URL"}
        env.update(SQLITE_PATH=str(Path(tmp) / "db.sqlite3"), DJANGO_SETTINGS_MODULE="config.settings",
                   REBL_DATA=str(Path(tmp) / "no-dataset"), PYTHONPATH=str(ROOT))
        run(FILL, "fill", env)
        results: dict[str, list[dict]] = {"as it runs (no torch)": [], "torch imported first": []}
        for _ in range(args.runs):
            results["as it runs (no torch)"].append(run(RUN, "plain", env))
            results["torch imported first"].append(run(RUN, "torch", env))
    print(f"quickstart --no-serve on an existing database, median of {args.runs} runs, load average "
          f"{os.getloadavg()[0]:.1f}")
    print(f"{'variant':<24} {'wall s':>8} {'CPU s':>8} {'peak RSS MB':>12}  torch loaded")
    for name, rows in results.items():
        med = {k: statistics.median(r[k] for r in rows) for k in ("wall", "cpu", "rss")}
        print(f"{name:<24} {med['wall']:8.2f} {med['cpu']:8.2f} {med['rss']:12.0f}  {rows[0].get('torch')}")


if __name__ == "__main__":
    main()
