"""Experimenter accounts: each experimenter logs in to the experimenter pages and sees only the
studies they own. They are ordinary Django users (no admin rights needed)."""
from __future__ import annotations

import secrets

from django.contrib.auth import get_user_model
from django.contrib.auth.password_validation import validate_password
from django.core.exceptions import ValidationError


class AccountError(ValueError):
    """The account cannot be created as asked."""


def create_experimenter(username: str, password: str | None = None) -> tuple[object, str]:
    """Create the experimenter ``username``; without ``password`` a random one is made.
    Returns (user, password). AccountError if the name is taken or the password too weak."""
    User = get_user_model()
    if User.objects.filter(username=username).exists():
        raise AccountError(f"an account named {username!r} exists already")
    password = password or secrets.token_urlsafe(12)
    user = User(username=username)
    try:
        User._meta.get_field("username").run_validators(username)
        validate_password(password, user)
    except ValidationError as exc:
        raise AccountError(f"account {username!r}: {' '.join(exc.messages)}") from None
    user.set_password(password)
    user.save()
    return user, password
