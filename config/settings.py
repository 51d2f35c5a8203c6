"""Settings, configured from the environment.

SECRET_KEY, DEBUG, ALLOWED_HOSTS and DATABASE_URL come from the environment. Without
DATABASE_URL the project runs on a SQLite file (``db.sqlite3`` beside manage.py) in WAL mode;
with ``DATABASE_URL=postgres://...`` it runs on PostgreSQL. ``REBL_DATA`` points at the
REBL-Pepper dataset. Production hardening is in ``config.settings_production``.
"""
from __future__ import annotations

import os
from datetime import timedelta
from pathlib import Path

import dj_database_url
from django.core.exceptions import ImproperlyConfigured

from config.proxy import proxy_hops

BASE_DIR = Path(__file__).resolve().parent.parent


def env_bool(name: str, default: bool) -> bool:
    value = os.environ.get(name)
    if value is None:
        return default
    return value.strip().lower() in {"1", "true", "yes", "on"}


DEBUG = env_bool("DEBUG", True)
# A fixed development key only while DEBUG is on; production settings demand SECRET_KEY.
SECRET_KEY = os.environ.get("SECRET_KEY", "dev-only-insecure-key-do-not-use-in-production")
ALLOWED_HOSTS = [h.strip() for h in os.environ.get("ALLOWED_HOSTS", "localhost,127.0.0.1,[::1]").split(",") if h.strip()]

INSTALLED_APPS = [
    "django.contrib.admin",
    "django.contrib.auth",
    "django.contrib.contenttypes",
    "django.contrib.sessions",
    "django.contrib.messages",
    "django.contrib.staticfiles",
    "axes",
    "generator",
    "robot",
    "analysis",
    "study",
]

MIDDLEWARE = [
    "django.middleware.security.SecurityMiddleware",
    "study.security.csp.ContentSecurityPolicyMiddleware",  # before WhiteNoise: static files carry it too (the worker's)
    "whitenoise.middleware.WhiteNoiseMiddleware",
    # Before anything reads the input: NUL bytes and deep JSON get 400 on every database.
    "study.security.input_guard.InputGuardMiddleware",
    "django.contrib.sessions.middleware.SessionMiddleware",
    "django.middleware.common.CommonMiddleware",
    "django.middleware.csrf.CsrfViewMiddleware",
    "django.contrib.auth.middleware.AuthenticationMiddleware",
    "django.contrib.messages.middleware.MessageMiddleware",
    "django.middleware.clickjacking.XFrameOptionsMiddleware",
    # Last, as django-axes asks: it turns a locked-out login into the lockout page.
    "axes.middleware.AxesMiddleware",
]

ROOT_URLCONF = "config.urls"
WSGI_APPLICATION = "config.wsgi.application"

TEMPLATES = [
    {
        "BACKEND": "django.template.backends.django.DjangoTemplates",
        "DIRS": [BASE_DIR / "templates"],
        "APP_DIRS": True,
        "OPTIONS": {
            "context_processors": [
                "django.template.context_processors.request",
                "django.contrib.auth.context_processors.auth",
                "django.contrib.messages.context_processors.messages",
                "study.security.csp.nonce",
            ],
        },
    },
]

SQLITE_PATH = Path(os.environ.get("SQLITE_PATH", BASE_DIR / "db.sqlite3"))
DATABASES = {
    "default": dj_database_url.config(
        default=f"sqlite:///{SQLITE_PATH}", conn_max_age=int(os.environ.get("CONN_MAX_AGE", "60"))
    )
}
if DATABASES["default"]["ENGINE"] == "django.db.backends.sqlite3":
    # WAL lets readers proceed while one writer commits; IMMEDIATE transactions take the write
    # lock up front so concurrent participants queue instead of failing with "database is locked".
    # Connections persist (CONN_MAX_AGE, per server thread) as on PostgreSQL: opening one and
    # setting its pragmas cost ~1.5 ms of every request under load (bench/load_study.py).
    DATABASES["default"]["OPTIONS"] = {
        "init_command": "PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL;",
        "transaction_mode": "IMMEDIATE",
        "timeout": 20,
    }

DEFAULT_AUTO_FIELD = "django.db.models.BigAutoField"

AUTH_PASSWORD_VALIDATORS = [
    {"NAME": "django.contrib.auth.password_validation.MinimumLengthValidator"},
    {"NAME": "django.contrib.auth.password_validation.CommonPasswordValidator"},
]

LANGUAGE_CODE = "en-us"
# The languages a study can run in (Study.language); the participant's pages speak the study's,
# not the browser's. Catalogues: locale/<code>/LC_MESSAGES/django.po, compiled to .mo by
# `python manage.py compile_translations` (bin/test, bin/serve and quickstart run it).
LANGUAGES = [("en", "English"), ("de", "Deutsch")]
LOCALE_PATHS = [BASE_DIR / "locale"]
TIME_ZONE = "UTC"
USE_I18N = True
USE_TZ = True

STATIC_URL = "static/"
STATIC_ROOT = BASE_DIR / "staticfiles"
STORAGES = {
    "default": {"BACKEND": "django.core.files.storage.FileSystemStorage"},
    "staticfiles": {"BACKEND": "django.contrib.staticfiles.storage.StaticFilesStorage"},
}

# Login throttling (django-axes, study.security.login_throttle): LOGIN_FAILURE_LIMIT failures of one
# username from one address lock that pair out of /experimenter/login/ and /admin/login/ for
# LOGIN_LOCKOUT_MINUTES (429, even with the right password); the same name from another address
# still logs in. A username with LOGIN_USERNAME_FAILURE_LIMIT failures from all addresses together
# is checked at most once per LOGIN_USERNAME_BACKOFF_SECONDS (a slower back-off, no lockout).
AUTHENTICATION_BACKENDS = ["study.security.login_throttle.LoginThrottleBackend", "django.contrib.auth.backends.ModelBackend"]
AXES_FAILURE_LIMIT = int(os.environ.get("LOGIN_FAILURE_LIMIT", "10"))
AXES_COOLOFF_TIME = timedelta(minutes=float(os.environ.get("LOGIN_LOCKOUT_MINUTES", "15")))
AXES_LOCKOUT_PARAMETERS = [["username", "ip_address"]]  # the pair, not either one alone
AXES_RESET_COOL_OFF_ON_FAILURE_DURING_LOCKOUT = False  # attempts during a lockout do not renew it
AXES_RESET_ON_SUCCESS = True
LOGIN_USERNAME_FAILURE_LIMIT = int(os.environ.get("LOGIN_USERNAME_FAILURE_LIMIT", "30"))
LOGIN_ADDRESS_FAILURE_LIMIT = int(os.environ.get("LOGIN_ADDRESS_FAILURE_LIMIT", "50"))  # names sprayed from one address
LOGIN_USERNAME_BACKOFF_SECONDS = int(os.environ.get("LOGIN_USERNAME_BACKOFF_SECONDS", "10"))
AXES_LOCKOUT_TEMPLATE = "registration/locked_out.html"
AXES_ENABLE_RETRY_AFTER_HEADER = True
AXES_CLIENT_IP_CALLABLE = "study.security.login_throttle.client_address"  # the proxy's header only when configured
AXES_VERBOSE = False  # study.security.login_throttle logs each lockout

# Trusted proxies in front (X-Forwarded-For entries they append) for the client address of the
# code-guess limit, the id lookups and the login throttle (study.security.ratelimit.client_ip);
# BEHIND_PROXY=true without it takes one (config.proxy).
try:
    CODE_GUESS_PROXY_HOPS, _PROXY_NOTE = proxy_hops(os.environ)
except ValueError as exc:
    raise ImproperlyConfigured(str(exc)) from None
# The participant-code guess limit (study.security.ratelimit).
CODE_GUESS_LIMIT = int(os.environ.get("CODE_GUESS_LIMIT", "20"))
CODE_GUESS_WINDOW = int(os.environ.get("CODE_GUESS_WINDOW", "600"))  # seconds from the first miss

LOGIN_URL = "login"
LOGIN_REDIRECT_URL = "/experimenter/"

# Where the REBL-Pepper dataset lives (see README: fetch_rebl). Default: the shared copy beside
# the project, as in development and CI.
REBL_DATA = Path(os.environ.get("REBL_DATA", BASE_DIR.parent / "shared" / "rebl-pepper-data"))
# Robot addresses (tcp://HOST:PORT) the server may connect to: comma-separated CIDRs. The
# default serves a lab LAN (the private IPv4 ranges); loopback and link-local are refused unless
# listed, e.g. ROBOT_ALLOWED_NETWORKS=192.168.0.0/16,127.0.0.1/32 for fake_pepper on this machine
# (study.lab.addresses). A lab narrows it to its robot's subnet, e.g. 192.168.1.0/24.
ROBOT_ALLOWED_NETWORKS = [n.strip() for n in os.environ.get(
    "ROBOT_ALLOWED_NETWORKS", "10.0.0.0/8,172.16.0.0/12,192.168.0.0/16").split(",") if n.strip()]
# Seconds to wait for a robot's connect; every failure to reach one (refused address, closed,
# filtered or silent port) takes this long, so the pages' answers tell nothing by their time.
ROBOT_CONNECT_TIMEOUT = float(os.environ.get("ROBOT_CONNECT_TIMEOUT", "5"))
# Generated stimulus library and other runtime files.
VAR_DIR = Path(os.environ.get("VAR_DIR", BASE_DIR / "var"))

LOGGING = {
    "version": 1,
    "disable_existing_loggers": False,
    "handlers": {"console": {"class": "logging.StreamHandler"}},
    "loggers": {
        "study": {"handlers": ["console"], "level": os.environ.get("STUDY_LOG_LEVEL", "INFO")},
        "robot": {"handlers": ["console"], "level": "INFO"},
        "axes": {"handlers": ["console"], "level": "WARNING"},
        # A server error's traceback goes to stderr (gunicorn's error log) also when DEBUG is off,
        # where Django's default would only mail it to ADMINS.
        "django.request": {"handlers": ["console"], "level": "ERROR"},
    },
}
