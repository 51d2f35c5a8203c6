"""Login throttling that an attacker cannot turn against the account (issue 21): the
(username, address) pair is locked, the username alone only slowed down, and a lockout is not
renewed by attempts during it. Addresses are REMOTE_ADDR values on loopback."""
from __future__ import annotations

import time
from datetime import timedelta

import pytest
from django.contrib.auth import get_user_model
from django.core.cache import cache
from django.test import Client

pytestmark = pytest.mark.django_db
URL = "/experimenter/login/"
PASSWORD = "the right password 42"
WRONG = 400  # a wrong password: the login form again, with its error


@pytest.fixture(autouse=True)
def throttle(settings):
    settings.PASSWORD_HASHERS = ["django.contrib.auth.hashers.MD5PasswordHasher"]  # fast; same flow
    get_user_model().objects.create_user("experimenter", password=PASSWORD)
    cache.clear()
    yield settings
    cache.clear()


def login(address: str, password: str, username: str = "experimenter"):
    return Client(REMOTE_ADDR=address).post(URL, {"username": username, "password": password})


def test_an_attacker_hammering_the_name_does_not_lock_out_the_person_at_a_new_address(throttle):
    """Fifty wrong passwords for "experimenter" from one address lock that address out of that
    account (429 from the limit on, the right password too); the experimenter at another address
    logs in at once, and other accounts from the attacker's address are not locked either."""
    limit = throttle.AXES_FAILURE_LIMIT
    codes = [login("127.0.0.2", "wrong").status_code for _ in range(50)]
    assert codes[:limit - 1] == [WRONG] * (limit - 1) and set(codes[limit - 1:]) == {429}
    assert login("127.0.0.2", PASSWORD).status_code == 429
    ok = login("127.0.0.3", PASSWORD)
    assert ok.status_code == 302 and ok["Location"] == "/experimenter/"
    get_user_model().objects.create_user("other", password="other's password 42")
    assert login("127.0.0.2", "other's password 42", username="other").status_code == 302


def test_a_name_hammered_from_many_addresses_is_slowed_not_locked(throttle):
    """Once a username has LOGIN_USERNAME_FAILURE_LIMIT failures from all addresses together, it
    is checked at most once per LOGIN_USERNAME_BACKOFF_SECONDS: an attempt in the back-off gets
    429 "please wait" without its password being checked (the right one too, and it does not
    count); after the wait the right password logs in from a new address."""
    throttle.LOGIN_USERNAME_FAILURE_LIMIT = 12
    throttle.LOGIN_USERNAME_BACKOFF_SECONDS = 30  # longer than any request takes on a loaded machine
    for i in range(4):  # 4 addresses x 3 failures: no pair reaches its limit
        for _ in range(3):
            assert login(f"127.0.0.{10 + i}", "wrong").status_code == WRONG
    assert login("127.0.0.20", "wrong").status_code == WRONG  # the first check in the back-off takes the slot
    refused = login("127.0.0.21", PASSWORD)
    assert refused.status_code == 429 and b"Please wait" in refused.content and b"30 seconds" in refused.content
    assert login("127.0.0.23", PASSWORD).status_code == 429  # still in the back-off: refused again
    cache.clear()  # the slot's 30 s have passed
    ok = login("127.0.0.22", PASSWORD)
    assert ok.status_code == 302


@pytest.mark.timing  # a 5 s lockout timed to 0.5 s: bin/test runs it alone, after the parallel pass
def test_attempts_during_a_lockout_do_not_renew_it(throttle):
    """A locked pair stays locked for LOGIN_LOCKOUT_MINUTES from its last counted failure, however
    many attempts come during the lockout: afterwards the right password gets in."""
    throttle.AXES_COOLOFF_TIME = timedelta(seconds=5)
    for _ in range(throttle.AXES_FAILURE_LIMIT):
        login("127.0.0.2", "wrong")
    last_counted = time.monotonic()  # the 10th failure was counted before this
    while time.monotonic() < last_counted + 2.5:  # renewed, the lock would last past 7.5 s
        assert login("127.0.0.2", "wrong").status_code == 429
        time.sleep(0.2)
    time.sleep(max(0.0, last_counted + 5.5 - time.monotonic()))
    assert login("127.0.0.2", PASSWORD).status_code == 302


def test_the_proxy_hop_gives_each_client_behind_the_proxy_its_own_pair(throttle):
    """Behind one trusted proxy (CODE_GUESS_PROXY_HOPS=1) the pair is keyed by the address the
    proxy saw: an attacker locking itself out does not lock out the experimenter behind the same
    proxy (REMOTE_ADDR the proxy's for both)."""
    throttle.CODE_GUESS_PROXY_HOPS = 1

    def via_proxy(client_address: str, password: str):
        return Client(REMOTE_ADDR="127.0.0.1", HTTP_X_FORWARDED_FOR=client_address).post(
            URL, {"username": "experimenter", "password": password})

    for _ in range(throttle.AXES_FAILURE_LIMIT):
        via_proxy("127.0.0.2", "wrong")
    assert via_proxy("127.0.0.2", PASSWORD).status_code == 429
    assert via_proxy("127.0.0.3", PASSWORD).status_code == 302
