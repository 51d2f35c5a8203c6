"""Run under the production settings in a child process (tests/study/test_security.py): checks
what only those settings show, and prints the findings as JSON."""
from __future__ import annotations

import io
import json
import os
import sys
import tempfile

import django

os.environ["DJANGO_SETTINGS_MODULE"] = "config.settings_production"
django.setup()

from django.contrib.auth import get_user_model  # noqa: E402
from django.core.management import call_command  # noqa: E402
from django.test import Client  # noqa: E402

out: dict = {}
buffer = io.StringIO()
try:
    call_command("check", deploy=True, fail_level="WARNING", stdout=buffer, stderr=buffer)
    out["check_deploy"] = "ok: " + buffer.getvalue().strip()
except Exception as exc:  # SystemCheckError lists the issues
    out["check_deploy"] = f"failed: {exc}"

# Pages name their static files by the manifest's hashed names, which collectstatic writes
# (bin/serve runs it first): here into a scratch directory.
static_root = tempfile.TemporaryDirectory(prefix="static-")  # removed when the probe exits
django.conf.settings.STATIC_ROOT = static_root.name
call_command("collectstatic", interactive=False, verbosity=0)

client = Client()
plain = client.get("/experimenter/login/")
out["http_status"], out["http_location"] = plain.status_code, plain.get("Location", "")
secure = client.get("/experimenter/login/", secure=True)
out["https_status"] = secure.status_code
out["hsts"] = secure.get("Strict-Transport-Security", "")
out["csrf_cookie"] = {k: bool(secure.cookies["csrftoken"][k]) for k in ("secure", "samesite")}
call_command("migrate", verbosity=0)
# The production hasher is slow on purpose; the cookies do not depend on it.
django.conf.settings.PASSWORD_HASHERS = ["django.contrib.auth.hashers.MD5PasswordHasher"]
get_user_model().objects.create_user("alice", password=sys.argv[1])
client.get("/experimenter/login/", secure=True)
login = client.post("/experimenter/login/", {"username": "alice", "password": sys.argv[1],
                                            "csrfmiddlewaretoken": client.cookies["csrftoken"].value}, secure=True)
out["login_status"] = login.status_code
out["session_cookie"] = {k: bool(login.cookies["sessionid"][k]) for k in ("secure", "httponly", "samesite")}
out["debug"] = django.conf.settings.DEBUG
print(json.dumps(out))
