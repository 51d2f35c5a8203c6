"""Production settings: ``DJANGO_SETTINGS_MODULE=config.settings_production``.

Everything of ``config.settings``, hardened for a server that participants reach over the
internet: DEBUG off, ``SECRET_KEY`` required, cookies only over HTTPS, HSTS, HTTPS redirect, static
files compressed and fingerprinted (served by WhiteNoise), and a cache that every gunicorn worker
shares (the participant-code rate limit counts there).

Environment:
- ``SECRET_KEY`` (required), ``ALLOWED_HOSTS`` (as in ``config.settings``);
- ``SECURE_SSL_REDIRECT`` (default true): redirect plain HTTP to HTTPS; turn off only when a proxy
  in front already does so;
- ``BEHIND_PROXY`` (default false): trust the proxy's ``X-Forwarded-Proto: https`` header, for a
  TLS-terminating proxy (nginx, a load balancer) in front of gunicorn; without
  ``CODE_GUESS_PROXY_HOPS`` it also takes the client address from one proxy hop of
  ``X-Forwarded-For`` (``config.proxy``; gunicorn logs that at start);
- ``SECURE_HSTS_SECONDS`` (default one year), ``CSRF_TRUSTED_ORIGINS`` (comma-separated origins);
- ``REDIS_URL`` (several app servers), ``CACHE_BACKEND``, ``CACHE_KEY_PREFIX``: the shared cache, below.
"""
from __future__ import annotations

import os

from django.core.exceptions import ImproperlyConfigured

from config import settings as _base

# A settings module is read as module globals: take every setting of the base explicitly by name
# (not a star import), then override below.
globals().update({name: value for name, value in vars(_base).items() if name.isupper()})
env_bool = _base.env_bool

DEBUG = False
SECRET_KEY = os.environ.get("SECRET_KEY", "")
if len(SECRET_KEY) < 50 or SECRET_KEY.startswith("dev-only-insecure"):
    raise ImproperlyConfigured(
        "SECRET_KEY must be set in the environment to a random string of at least 50 characters "
        "for production, e.g. python -c 'import secrets; print(secrets.token_urlsafe(50))'"
    )

SESSION_COOKIE_SECURE = True
CSRF_COOKIE_SECURE = True
SESSION_COOKIE_HTTPONLY = True
SESSION_COOKIE_SAMESITE = "Lax"
CSRF_COOKIE_SAMESITE = "Lax"
SECURE_SSL_REDIRECT = env_bool("SECURE_SSL_REDIRECT", True)
if env_bool("BEHIND_PROXY", False):
    SECURE_PROXY_SSL_HEADER = ("HTTP_X_FORWARDED_PROTO", "https")
SECURE_HSTS_SECONDS = int(os.environ.get("SECURE_HSTS_SECONDS", str(365 * 24 * 3600)))
SECURE_HSTS_INCLUDE_SUBDOMAINS = env_bool("SECURE_HSTS_INCLUDE_SUBDOMAINS", True)
# The preload directive only permits submitting the domain to the browsers' list; it submits nothing.
SECURE_HSTS_PRELOAD = env_bool("SECURE_HSTS_PRELOAD", True)
SECURE_CONTENT_TYPE_NOSNIFF = True
SECURE_REFERRER_POLICY = "same-origin"
X_FRAME_OPTIONS = "DENY"
CSRF_TRUSTED_ORIGINS = [o.strip() for o in os.environ.get("CSRF_TRUSTED_ORIGINS", "").split(",") if o.strip()]

# WhiteNoise serves collected static files, compressed and with content hashes in their names.
STORAGES = {
    **_base.STORAGES,
    "staticfiles": {"BACKEND": "whitenoise.storage.CompressedManifestStaticFilesStorage"},
}

# One cache for all gunicorn workers (a per-process LocMemCache would let a guesser spread
# attempts over workers): it holds the code-guess counts (study.security.counters), the login
# lockouts when on Redis, the robot's state and the participants' unchanging part
# (study.participant.cache). ``REDIS_URL`` set (e.g. redis://127.0.0.1:6379/0): Django's own
# RedisCache, shared by several app servers (docs/deploy.md), and django-axes keeps its lockout
# counters there too (add/incr: atomic). Without it, ``CACHE_BACKEND=file`` (default): files
# under VAR_DIR/cache, shared by the workers of one machine, and a lookup of an absent key is
# one failed open(), so the rate limit costs the participants' requests next to nothing;
# ``CACHE_BACKEND=database``: the table made by ``createcachetable`` (bin/serve runs it). Both
# are single-machine caches: their counters are locked per machine. ``CACHE_KEY_PREFIX`` keeps
# several deployments on one Redis apart.
REDIS_URL = os.environ.get("REDIS_URL", "").strip()
_CACHE_BACKEND = os.environ.get("CACHE_BACKEND", "redis" if REDIS_URL else "file")
_KEY_PREFIX = os.environ.get("CACHE_KEY_PREFIX", "")
if _CACHE_BACKEND == "redis":
    if not REDIS_URL:
        raise ImproperlyConfigured("CACHE_BACKEND=redis needs REDIS_URL, e.g. redis://127.0.0.1:6379/0")
    CACHES = {"default": {"BACKEND": "django.core.cache.backends.redis.RedisCache", "LOCATION": REDIS_URL,
                          "KEY_PREFIX": _KEY_PREFIX}}
    AXES_HANDLER = "axes.handlers.cache.AxesCacheHandler"
    AXES_CACHE = "default"
elif REDIS_URL:
    raise ImproperlyConfigured(f"REDIS_URL is set but CACHE_BACKEND is {_CACHE_BACKEND!r}: unset CACHE_BACKEND "
                               "(or set it to 'redis') to use Redis, or unset REDIS_URL")
elif _CACHE_BACKEND == "file":
    CACHES = {"default": {"BACKEND": "django.core.cache.backends.filebased.FileBasedCache",
                          "LOCATION": str(_base.VAR_DIR / "cache"), "KEY_PREFIX": _KEY_PREFIX}}
elif _CACHE_BACKEND == "database":
    CACHES = {"default": {"BACKEND": "django.core.cache.backends.db.DatabaseCache", "LOCATION": "django_cache",
                          "KEY_PREFIX": _KEY_PREFIX}}
else:
    raise ImproperlyConfigured(f"CACHE_BACKEND must be 'redis', 'file' or 'database', got {_CACHE_BACKEND!r}")
