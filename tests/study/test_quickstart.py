"""Importing the stimuli and the quickstart command."""
from __future__ import annotations

import pytest
from django.contrib.auth import authenticate, get_user_model
from django.core.management import CommandError, call_command

from study.models import Participant, Stimulus, Study
from study.stimuli.importer import StimulusError, import_designed, save_stimuli
from tests.study.factories import make_animation

pytestmark = pytest.mark.django_db


def test_designed_animations_import_once_with_provenance(rebl_dir):
    """The dataset's 36 designed animations become stimuli (id, source, frames, SHA-256); a second
    import changes nothing."""
    first = import_designed(rebl_dir, progress=False)
    assert first.created == 36
    assert import_designed(rebl_dir, progress=False).unchanged == 36
    happy = Stimulus.objects.get(animation="Happy_4")
    assert happy.kind == "designed" and happy.source == "Happy_4" and happy.fps == 25
    assert happy.to_animation().sha256() == happy.sha256 and happy.n_frames == happy.to_animation().n_frames


def test_changed_frames_of_a_shown_stimulus_are_refused(participant):
    """Re-importing a stimulus a participant has seen, with other frames, stops the import."""
    shown = participant.presentations.first().stimulus
    with pytest.raises(StimulusError, match=f"stimulus {shown.animation}: its frames differ"):
        save_stimuli([(make_animation(shown.animation, n_frames=9, seed=99), shown.kind, {})], progress=False,
                     library=shown.library)
    assert Stimulus.objects.get(pk=shown.pk).n_frames == 3


def fake_imports(monkeypatch) -> list:
    """The imports themselves are tested above and in tests/generator; here tiny stand-ins with the
    real ids (36 designed, 216 generated). Returns the dataset directories asked for."""
    from generator.checkpoint_file import checkpoint_path, file_sha256
    from tests.study.factories import create_stimuli, test_library

    asked = []

    def import_designed(data_dir, progress=True):
        asked.append(data_dir)
        create_stimuli(n_frames=2, n_designed=36, longitudes=[])
        return "36 new"

    def import_generated(checkpoint=None, progress=True, *, steps="radius"):
        create_stimuli(n_frames=2, n_designed=0, library=test_library(file_sha256(checkpoint_path(checkpoint)), steps))
        return "216 new"
    monkeypatch.setattr("study.quickstart.import_designed", import_designed)
    monkeypatch.setattr("study.quickstart.import_generated", import_generated)
    return asked


def test_quickstart_creates_the_demo_study_links_and_login(rebl_dir, monkeypatch, capsys, settings):
    """quickstart --no-serve imports the stimuli from REBL_DATA, creates study `demo` with the
    virtual robot and links, and prints links and a login that works; a second run keeps the
    study, the links and the password (it says so), and --new-password replaces the password."""
    settings.REBL_DATA = rebl_dir
    settings.PASSWORD_HASHERS = ["django.contrib.auth.hashers.MD5PasswordHasher"]  # speed, not security
    asked = fake_imports(monkeypatch)
    call_command("quickstart", "--no-serve")
    assert asked == [rebl_dir]
    out = capsys.readouterr().out
    study = Study.objects.get(name="demo")
    assert study.robot_address == "virtual" and Stimulus.objects.count() == 36 + 216
    codes = list(study.participants.values_list("code", flat=True))
    assert len(codes) == 5 and all(f"/p/{c}/" in out for c in codes)
    password = out.split("password: ")[1].split()[0]
    assert authenticate(username="experimenter", password=password) is not None
    call_command("quickstart", "--no-serve")  # a second run keeps the study, its links and the password
    assert Study.objects.count() == 1 and Participant.objects.count() == 5
    assert "password: unchanged" in capsys.readouterr().out
    assert authenticate(username="experimenter", password=password) is not None
    call_command("quickstart", "--no-serve", "--new-password")
    new = capsys.readouterr().out.split("password: ")[1].split()[0]
    assert new != password and authenticate(username="experimenter", password=new) is not None
    assert authenticate(username="experimenter", password=password) is None


def test_quickstart_without_dataset_and_download_says_how_to_get_it(tmp_path, settings):
    """With --no-download and no dataset, quickstart stops and names fetch_rebl and REBL_DATA."""
    settings.REBL_DATA = tmp_path / "nowhere"
    with pytest.raises(CommandError, match="fetch_rebl") as info:
        call_command("quickstart", "--no-serve", "--no-download")
    assert "REBL_DATA" in str(info.value) and str(tmp_path / "nowhere") in str(info.value)
    assert not (tmp_path / "nowhere").exists()


def test_quickstart_falls_back_to_the_instructions_when_the_download_fails(tmp_path, settings, monkeypatch):
    """Without the dataset quickstart tries to download it; when that fails (here: an address
    where nothing listens) it stops with the reason and the ways to get the dataset, and leaves
    nothing at REBL_DATA."""
    settings.REBL_DATA = tmp_path / "nowhere"
    monkeypatch.setattr("study.quickstart.DATASET_URL", "http://127.0.0.1:1/rebl-pepper-data.zip")
    with pytest.raises(CommandError, match="downloading it failed: cannot download http://127.0.0.1:1/") as info:
        call_command("quickstart", "--no-serve")
    assert "fetch_rebl --from DIR" in str(info.value) and "REBL_DATA" in str(info.value)
    assert not (tmp_path / "nowhere").exists() and not Study.objects.exists()


def test_quickstart_fetches_a_missing_dataset_and_imports_it(rebl_dir, tmp_path, settings, monkeypatch, capsys):
    """Without the dataset quickstart fetches it with fetch_rebl into REBL_DATA (here from the
    shared copy instead of the network: fetch_rebl verifies either the same way), then imports it."""
    import generator.fetch

    real = generator.fetch.fetch_rebl
    fetched = []

    def fetch_rebl(dest, url=None, **kwargs):
        fetched.append(url)
        return real(dest, source=rebl_dir)
    monkeypatch.setattr(generator.fetch, "fetch_rebl", fetch_rebl)
    settings.REBL_DATA = tmp_path / "rebl"
    settings.PASSWORD_HASHERS = ["django.contrib.auth.hashers.MD5PasswordHasher"]
    asked = fake_imports(monkeypatch)
    call_command("quickstart", "--no-serve")
    assert fetched == [generator.fetch.ZIP_URL] and asked == [tmp_path / "rebl"]
    assert (tmp_path / "rebl" / "original_animations" / "data_raw.csv").is_file()
    assert "downloaded and verified" in capsys.readouterr().out


def test_quickstart_on_a_taken_port_stops_first_and_suggests_a_free_one(settings, tmp_path):
    """When the port is in use, quickstart stops before changing anything (no account, no study,
    no password reset) and suggests --addrport with a free port."""
    import socket

    settings.REBL_DATA = tmp_path / "nowhere"  # would fail later: the port check must come first
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        with pytest.raises(CommandError, match=f"Port {port} on 127.0.0.1 is already in use") as info:
            call_command("quickstart", "--addrport", f"127.0.0.1:{port}")
    message = str(info.value)
    assert "Nothing was changed" in message and "quickstart --addrport 127.0.0.1:" in message
    suggested = int(message.rsplit(":", 1)[1])
    assert suggested != port
    assert not Study.objects.exists() and not get_user_model().objects.exists()


def test_addrport_is_read_as_runserver_reads_it():
    """--addrport takes PORT, HOST:PORT or [IPv6]:PORT; anything else is refused with the expected form."""
    from study.quickstart import QuickstartError, parse_addrport

    assert parse_addrport("8001") == ("127.0.0.1", 8001)
    assert parse_addrport("0.0.0.0:8000") == ("0.0.0.0", 8000)
    assert parse_addrport("[::1]:8000") == ("::1", 8000)
    with pytest.raises(QuickstartError, match="expected PORT or HOST:PORT"):
        parse_addrport("localhost:http")


# Run in a fresh interpreter: the test process has long imported torch for other tests.
NO_TORCH_RUN = """
import json, sys
import django
django.setup()
from django.core.management import call_command
call_command("migrate", verbosity=0)
from generator.checkpoint_file import DEFAULT_CHECKPOINT, file_sha256
from tests.study.factories import create_stimuli, test_library
if sys.argv[1] == "fill":  # an existing database: the dataset's 36 and the committed checkpoint's library
    create_stimuli(n_frames=2, n_designed=36, library=test_library(file_sha256(DEFAULT_CHECKPOINT)))
else:
    call_command("quickstart", "--no-serve", "--links", "1")
print(json.dumps({"torch": "torch" in sys.modules, "generator.checkpoint": "generator.checkpoint" in sys.modules}))
"""


def test_quickstart_on_an_existing_database_does_not_import_torch(tmp_path):
    """quickstart on a database that holds the stimuli and the committed checkpoint's library
    version finds them (hashing the checkpoint file) without importing torch or generator.checkpoint."""
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    env = {k: v for k, v in os.environ.items() if k != "DATABASE_URL"}
    env.update(SQLITE_PATH=str(tmp_path / "db.sqlite3"), DJANGO_SETTINGS_MODULE="config.settings",
               REBL_DATA=str(tmp_path / "no-dataset"), PYTHONPATH=str(root))
    runs = {}
    for what in ("fill", "quickstart"):
        done = subprocess.run([sys.executable, "-c", NO_TORCH_RUN, what], cwd=root, env=env, capture_output=True,
                              text=True, timeout=300)
        assert done.returncode == 0, done.stderr[-3000:]
        runs[what] = json.loads(done.stdout.strip().splitlines()[-1])
    assert runs["quickstart"] == {"torch": False, "generator.checkpoint": False}, runs
