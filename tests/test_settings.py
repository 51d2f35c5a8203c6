"""The settings read from the environment (config.settings)."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def database_settings(**env) -> dict:
    """config.settings' default database under ``env`` (a fresh interpreter: settings are read once)."""
    environ = {k: v for k, v in os.environ.items() if k not in ("DATABASE_URL", "CONN_MAX_AGE")}
    code = "import json; from config import settings; print(json.dumps(settings.DATABASES['default'], default=str))"
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env={**environ, **env}, capture_output=True,
                         text=True, check=True)
    return json.loads(out.stdout)


def test_sqlite_keeps_its_connections_between_requests(tmp_path):
    """On SQLite, as on PostgreSQL, each server thread keeps its connection (CONN_MAX_AGE, default
    60 s): opening one and setting its pragmas cost ~1.5 ms of every request under load. WAL,
    synchronous=NORMAL and IMMEDIATE transactions stay."""
    db = database_settings(SQLITE_PATH=str(tmp_path / "db.sqlite3"))
    assert db["ENGINE"] == "django.db.backends.sqlite3" and db["CONN_MAX_AGE"] == 60
    assert "journal_mode=WAL" in db["OPTIONS"]["init_command"] and "synchronous=NORMAL" in db["OPTIONS"]["init_command"]
    assert db["OPTIONS"]["transaction_mode"] == "IMMEDIATE"
    assert database_settings(SQLITE_PATH=str(tmp_path / "db.sqlite3"), CONN_MAX_AGE="0")["CONN_MAX_AGE"] == 0


def test_postgresql_keeps_its_connections_between_requests():
    """DATABASE_URL=postgres://... keeps each thread's connection for CONN_MAX_AGE (default 60 s)."""
    db = database_settings(DATABASE_URL="postgres://user@db.example.org:5432/study")
    assert db["ENGINE"] == "django.db.backends.postgresql" and db["CONN_MAX_AGE"] == 60


def test_a_server_error_is_logged_to_stderr_without_debug(client, settings, monkeypatch):
    """With DEBUG off (as in production) a view that raises answers 500 and its traceback is
    written to stderr by the console handler, where gunicorn's error log and the load bench see it."""
    import io
    import logging

    from study.participant import views as participant_views

    def broken(code, lock=False):
        raise RuntimeError("database gone")

    settings.DEBUG = False
    monkeypatch.setattr(participant_views, "get_participant", broken)
    handler = next(h for h in logging.getLogger("django.request").handlers if isinstance(h, logging.StreamHandler))
    stream = io.StringIO()
    monkeypatch.setattr(handler, "stream", stream)
    client.raise_request_exception = False
    assert client.get("/p/abcdefghijklmnopqrst/").status_code == 500
    assert "Internal Server Error: /p/abcdefghijklmnopqrst/" in stream.getvalue()
    assert "RuntimeError: database gone" in stream.getvalue()
