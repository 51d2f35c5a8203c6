"""Shared test fixtures: where the REBL-Pepper dataset is, and a scratch directory."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from tests import tools

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def rebl_dir() -> Path:
    """The REBL-Pepper dataset: ``REBL_DATA`` or ``../shared/rebl-pepper-data`` (CI)."""
    path = Path(os.environ.get("REBL_DATA", ROOT.parent / "shared" / "rebl-pepper-data"))
    if not (path / "original_animations" / "data_raw.csv").exists():
        pytest.fail(f"REBL-Pepper dataset not found at {path}; set REBL_DATA (see README)")
    return path


@pytest.fixture(scope="session")
def artifacts_dir() -> Path:
    """Where tests leave files for people to look at (screenshots, reports)."""
    path = ROOT / "artifacts"
    path.mkdir(exist_ok=True)
    return path


def pytest_collection_modifyitems(config, items):
    """A test whose outside tool (tests/tools.py) this machine lacks is skipped with the reason,
    except under CI, where it runs and fails."""
    if tools.required():
        return
    missing = tools.missing()
    for item in items:
        for marker, reason in missing.items():
            if item.get_closest_marker(marker):
                item.add_marker(pytest.mark.skip(reason=reason))


# Debian's Chromium, headless, with no background traffic (the machine has no internet).
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]


@pytest.fixture(scope="module")
def browser():
    """Headless Chromium through Playwright. Playwright's sync API keeps an asyncio loop on this
    thread, which Django's async-safety check mistakes for async code around the test database's
    setup; the calls are synchronous, so the check is lifted while the browser runs."""
    from playwright.sync_api import sync_playwright

    previous = os.environ.get("DJANGO_ALLOW_ASYNC_UNSAFE")
    os.environ["DJANGO_ALLOW_ASYNC_UNSAFE"] = "true"
    try:
        with sync_playwright() as p:
            b = p.chromium.launch(executable_path=str(tools.CHROMIUM), args=CHROMIUM_ARGS)
            yield b
            b.close()
    finally:
        if previous is None:
            os.environ.pop("DJANGO_ALLOW_ASYNC_UNSAFE", None)
        else:
            os.environ["DJANGO_ALLOW_ASYNC_UNSAFE"] = previous


LOOPBACK_ROBOTS = "127.0.0.0/8"  # where the tests' simulated Peppers listen


@pytest.fixture(autouse=True)
def robots_on_loopback(settings):
    """The study server connects only to robots in ROBOT_ALLOWED_NETWORKS (loopback is not in
    its default); the tests' simulated Peppers listen on loopback, so the tests allow it.
    tests/study/test_security.py takes it away again to check the refusal."""
    settings.ROBOT_ALLOWED_NETWORKS = [*settings.ROBOT_ALLOWED_NETWORKS, LOOPBACK_ROBOTS]


FAKE_PEPPER_SPEED = 20.0  # the fake Pepper's timeline runs 20x faster than real time in tests


@pytest.fixture
def fake_pepper():
    """A simulated Pepper speaking NAOqi on a free loopback port, at ``FAKE_PEPPER_SPEED``."""
    from robot.fake_pepper import FakePepper

    pepper = FakePepper(speed=FAKE_PEPPER_SPEED)
    pepper.serve("tcp://127.0.0.1:0")
    yield pepper
    pepper.close()
