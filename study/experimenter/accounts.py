"""Experimenter accounts: each experimenter logs in to the experimenter pages and sees only the
studies they own. They are ordinary Django users (no admin rights needed)."""
from __future__ import annotations

import secrets

from django.contrib.auth import get_user_model, views as auth_views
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


class LoginView(auth_views.LoginView):
    """Django's login page, answering 400 when the form is refused (wrong password, bad input),
    as every other form of the site does, so a client can tell a refusal from the page."""

    def form_invalid(self, form):
        return self.render_to_response(self.get_context_data(form=form), status=400)
