"""Everything a new user needs to see the study run: database, stimuli, a demo study with links.

``prepare_demo`` migrates, imports the designed animations from ``REBL_DATA`` (downloading and
verifying the dataset first when it is missing and the network allows) and the generated library
of the committed checkpoint (each only when missing: on an existing database a new checkpoint's
library is imported once, as a new library version that new studies get, while existing
studies, ``demo`` too, keep theirs), creates the experimenter account (its password is set on
the first run and kept after, unless asked for a new one) and the study ``demo`` (virtual robot)
with a few unused participant links, and returns what to print. ``python manage.py quickstart``
checks first that the server's port is free, then starts the development server.
"""
from __future__ import annotations

import errno
import secrets
import socket
from dataclasses import dataclass, field
from pathlib import Path

from django.conf import settings
from django.contrib.auth import get_user_model
from django.core.management import call_command

from generator.checkpoint_file import checkpoint_path
from study.models import Participant, Stimulus, Study
from study.participant.plan import create_participants
from study.stimuli.importer import StimulusError, import_designed, import_generated, library_imported

DEMO_STUDY = "demo"
DEMO_SEED = 20210412
DEMO_USER = "experimenter"
DEMO_LINKS = 5
N_DESIGNED, N_GENERATED = 36, 216


class QuickstartError(Exception):
    """Something the user has to provide first (the dataset, a checkpoint, a free port)."""


def parse_addrport(addrport: str) -> tuple[str, int]:
    """``"127.0.0.1:8000"``, ``"8000"`` or ``"[::1]:8000"`` as (host, port), as runserver reads it."""
    host, sep, port = addrport.rpartition(":")
    if not sep:
        host, port = "127.0.0.1", addrport
    if not port.isdigit() or not 0 < int(port) < 65536:
        raise QuickstartError(f"--addrport {addrport!r}: expected PORT or HOST:PORT with a port 1-65535")
    return (host.strip("[]") or "127.0.0.1"), int(port)


def port_free(host: str, port: int) -> bool:
    """True when a server could listen on (host, port) now."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as sock:
        # As runserver binds (SO_REUSEADDR): a port left in TIME_WAIT counts as free.
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind((host, port))
        except OSError as exc:
            if exc.errno in (errno.EADDRINUSE, errno.EACCES):
                return False
            raise QuickstartError(f"cannot serve on {host}:{port}: {exc.strerror}") from None
    return True


def check_port(addrport: str, tries: int = 20) -> None:
    """QuickstartError, before anything is changed, when ``addrport`` is taken: names a free port
    to use instead with ``--addrport``."""
    host, port = parse_addrport(addrport)
    if port_free(host, port):
        return
    free = next((p for p in range(port + 1, min(port + 1 + tries, 65536)) if port_free(host, p)), None)
    suggestion = (f"python manage.py quickstart --addrport {host}:{free}" if free
                  else "python manage.py quickstart --addrport HOST:PORT with a free port")
    raise QuickstartError(
        f"Port {port} on {host} is already in use (another server, perhaps an earlier quickstart: stop it "
        f"with Ctrl+C in its terminal). Nothing was changed. To serve on a free port instead:\n    {suggestion}")


@dataclass
class Demo:
    study: Study
    username: str
    password: str
    codes: list[str]
    notes: list[str] = field(default_factory=list)


def fetch_dataset(data_dir: Path, download: bool = True, url: str | None = None) -> str:
    """Download and verify the dataset into ``data_dir`` (``fetch_rebl``, with a progress bar);
    QuickstartError with the ways to get it when ``download`` is off or the download fails."""
    from generator.fetch import ZIP_URL, FetchError, fetch_rebl

    how = ("Get it (CC BY 4.0, github.com/minamar/rebl-pepper-data) with\n"
           "    python manage.py fetch_rebl            # downloads and verifies it\n"
           "    python manage.py fetch_rebl --from DIR # or takes a local copy\n"
           "or point REBL_DATA at your copy: REBL_DATA=/path/to/rebl-pepper-data python manage.py quickstart")
    if not download:
        raise QuickstartError(f"The REBL-Pepper dataset was not found at {data_dir}.\n{how}")
    url = url or DATASET_URL or ZIP_URL
    print(f"The REBL-Pepper dataset is not at {data_dir}: downloading it from {url}", flush=True)
    try:
        fetch_rebl(data_dir, url=url)
    except FetchError as exc:
        raise QuickstartError(f"The REBL-Pepper dataset was not found at {data_dir}, and downloading it "
                              f"failed: {exc}\n{how}") from None
    return f"REBL-Pepper dataset downloaded and verified at {data_dir}"


# Where quickstart downloads the dataset from (None: generator.fetch.ZIP_URL); tests point it elsewhere.
DATASET_URL: str | None = None


def ensure_stimuli(data_dir: Path, checkpoint: str | Path | None = None, download: bool = True) -> list[str]:
    """Import what is missing (downloading the dataset first when it is missing and ``download``);
    returns notes on what was done. QuickstartError says how to get the dataset or the checkpoint."""
    from generator.dataset import DatasetError

    notes = []
    if Stimulus.objects.filter(kind="designed", library__isnull=True, glitch_repair=True).count() < N_DESIGNED:
        if not (Path(data_dir) / "original_animations" / "data_raw.csv").exists():
            notes.append(fetch_dataset(Path(data_dir), download))
        try:
            notes.append(f"designed animations from {data_dir}: {import_designed(data_dir)}")
        except DatasetError as exc:
            raise QuickstartError(f"The dataset at {data_dir} is not valid: {exc}") from None
    try:
        imported = library_imported(checkpoint)
    except StimulusError as exc:
        raise QuickstartError(f"Cannot build the stimulus library: {exc}\n"
                              "Train the generator first: python manage.py train_cvae (see README).") from None
    if imported is None:
        from generator.checkpoint import CheckpointError  # imports torch: only when a library is built

        try:
            notes.append(f"generated library from {checkpoint_path(checkpoint)}: {import_generated(checkpoint)}")
        except CheckpointError as exc:
            raise QuickstartError(
                f"Cannot build the stimulus library: {exc}\n"
                "Train the generator first: python manage.py train_cvae (see README).") from None
    return notes


def prepare_demo(data_dir: Path | None = None, checkpoint: str | Path | None = None, links: int = DEMO_LINKS,
                 new_password: bool = False, download: bool = True) -> Demo:
    """Migrate, import the stimuli, create the experimenter and the demo study with ``links`` unused
    links. The experimenter's password is made on the first run and kept after (``Demo.password``
    is then ""), so a login that worked keeps working; ``new_password`` sets a new one."""
    call_command("compile_translations", verbosity=0)  # the .mo files of the participant's languages
    call_command("migrate", verbosity=0, interactive=False)
    notes = ensure_stimuli(Path(data_dir or settings.REBL_DATA), checkpoint, download)
    user, created = get_user_model().objects.get_or_create(username=DEMO_USER)
    password = ""
    if created or new_password or not user.has_usable_password():
        password = secrets.token_urlsafe(9)
        user.set_password(password)
        user.save()
    study, _ = Study.objects.get_or_create(name=DEMO_STUDY, owner=user, defaults={"seed": DEMO_SEED, "robot_address": "virtual"})
    unused = list(study.participants.filter(status=Participant.Status.NEW).order_by("created_at", "id"))
    if len(unused) < links:
        unused += create_participants(study, links - len(unused))
    return Demo(study, DEMO_USER, password, [p.code for p in unused[:links]], notes)
