"""bin/test, the README's test command: its PostgreSQL pass runs when a server answers, is
skipped with a clear message when none does, and is required under CI."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
UNREACHABLE = "postgres://postgres@127.0.0.1:1/none"  # port 1: nothing listens there
# A tiny selection for the first pass (this file's own quick test).
SELECTION = ["tests/test_bin_test.py::test_pg_reachable_names_why_a_server_does_not_answer", "-q", "-p", "no:cacheprovider"]


def run_bin_test(**env) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", "bin/test", *SELECTION], cwd=ROOT, capture_output=True, text=True,
                          env={**os.environ, "TEST_DATABASE_URL": UNREACHABLE, **env}, timeout=300)


def test_pg_reachable_names_why_a_server_does_not_answer():
    """bin/pg_reachable.py exits 1 and gives the reason for an address where no server listens."""
    result = subprocess.run([sys.executable, "bin/pg_reachable.py", UNREACHABLE], cwd=ROOT,
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 1 and f"PostgreSQL not reachable at {UNREACHABLE}" in result.stderr


def test_without_postgresql_the_test_command_passes_and_says_the_pass_was_skipped():
    """With no server at TEST_DATABASE_URL and CI unset, bin/test passes on the SQLite pass and
    prints that the PostgreSQL pass was skipped."""
    env = {k: v for k, v in os.environ.items() if k != "CI"}
    result = subprocess.run(["bash", "bin/test", *SELECTION], cwd=ROOT, capture_output=True, text=True,
                            env={**env, "TEST_DATABASE_URL": UNREACHABLE}, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "1 passed" in result.stdout
    assert "PostgreSQL pass SKIPPED" in result.stderr and UNREACHABLE in result.stderr


def test_under_ci_the_postgresql_pass_is_required():
    """With CI=true and no server, bin/test fails and says PostgreSQL is required."""
    result = run_bin_test(CI="true")
    assert result.returncode == 1
    assert "PostgreSQL is required" in result.stderr and "SKIPPED" not in result.stderr


def test_with_postgresql_the_second_pass_runs_on_it(tmp_path):
    """When pg_reachable says a server answers, bin/test runs the study's tests with DATABASE_URL
    set to TEST_DATABASE_URL (a stand-in python records the calls). Each pass runs on
    TEST_WORKERS processes, except the tests marked ``timing``, which run alone after it."""
    calls = tmp_path / "calls"
    fake = tmp_path / "python"
    fake.write_text(f'#!/usr/bin/env bash\necho "DATABASE_URL=${{DATABASE_URL:-}} $*" >> {calls}\n')
    fake.chmod(0o755)
    result = run_bin_test(PATH=f"{tmp_path}:{os.environ['PATH']}", TEST_WORKERS="3")
    assert result.returncode == 0, result.stderr
    lines = calls.read_text().splitlines()
    selection = " ".join(SELECTION)
    assert lines == [
        "DATABASE_URL= manage.py compile_translations -v 0",  # the build step first
        "DATABASE_URL= -m tests.tools",  # what this machine skips
        f"DATABASE_URL= -m pytest -n 3 -m not timing {selection}",
        f"DATABASE_URL= -m pytest -m timing {selection}",
        f"DATABASE_URL= bin/pg_reachable.py {UNREACHABLE}",
        f"DATABASE_URL={UNREACHABLE} -m pytest -n 3 -m not timing and not browser tests/study {selection}",
        f"DATABASE_URL={UNREACHABLE} -m pytest -m timing and not browser tests/study {selection}",
    ]
    assert "bin/test: wall time" in result.stdout


def test_a_pass_that_selects_no_timing_test_is_no_failure_but_a_failing_test_is(tmp_path):
    """pytest's exit 5 (nothing collected) from either half of a pass does not fail bin/test; any
    other exit code does, and stops it there."""
    calls = tmp_path / "calls"
    fake = tmp_path / "python"
    fake.write_text(f'#!/usr/bin/env bash\necho "$*" >> {calls}\n'
                    'case "$*" in *"-m timing"*) exit "$TIMING_EXIT";; esac\n')
    fake.chmod(0o755)
    env = {"PATH": f"{tmp_path}:{os.environ['PATH']}"}
    assert run_bin_test(**env, TIMING_EXIT="5").returncode == 0
    calls.unlink()
    failed = run_bin_test(**env, TIMING_EXIT="1")
    assert failed.returncode == 1
    assert not any(line.startswith("bin/pg_reachable.py") for line in calls.read_text().splitlines())  # stopped there


def test_without_chromium_or_tex_the_test_command_says_which_passes_it_skips(tmp_path, monkeypatch):
    """On a machine without Chromium and TeX, ``python -m tests.tools`` (bin/test's second step)
    names both skipped passes and how to install their tools; under CI it names none (there they
    are required, and their tests fail instead)."""
    from tests import tools

    monkeypatch.setattr(tools, "CHROMIUM", tmp_path / "no-chromium")
    monkeypatch.setattr(tools.shutil, "which", lambda name: None)
    monkeypatch.delenv("CI", raising=False)
    assert set(tools.missing()) == {"browser", "tex"}
    assert "apt-get install chromium" in tools.missing()["browser"]
    assert not tools.required()
    monkeypatch.setenv("CI", "true")
    assert tools.required()


def test_a_browser_test_is_skipped_with_the_reason_where_chromium_is_missing(tmp_path):
    """pytest on a machine without Chromium (CI unset) reports a browser test as skipped with
    the reason; with CI=true the same test is not skipped."""
    probe = tmp_path / "test_probe.py"
    probe.write_text("import pytest\n\n@pytest.mark.browser\ndef test_needs_chromium():\n    pass\n")
    conftest = tmp_path / "conftest.py"
    conftest.write_text("from tests import tools\nfrom pathlib import Path\ntools.CHROMIUM = Path('/nonexistent/chromium')\n"
                        "pytest_plugins = []\nfrom tests.conftest import pytest_collection_modifyitems  # noqa: F401\n")
    env = {k: v for k, v in os.environ.items() if k != "CI"}
    env["PYTHONPATH"] = str(ROOT)
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider", "-p", "no:django",
                          "-c", os.devnull, "--rootdir", str(tmp_path), str(probe)],
                         cwd=tmp_path, capture_output=True, text=True, env=env, timeout=120)
    assert "1 skipped" in run.stdout and "no Chromium at /nonexistent/chromium" in run.stdout, run.stdout + run.stderr
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:django",
                          "-c", os.devnull, "--rootdir", str(tmp_path), str(probe)],
                         cwd=tmp_path, capture_output=True, text=True, env={**env, "CI": "true"}, timeout=120)
    assert "1 passed" in run.stdout, run.stdout + run.stderr
