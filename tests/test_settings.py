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
