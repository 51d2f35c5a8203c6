"""Which robot addresses the server may connect to: ``settings.ROBOT_ALLOWED_NETWORKS``.

A study's robot address makes the server open TCP connections (dashboard polls, test plays,
participants' plays, the twin view). Without a check an experimenter could point it at the
server's own loopback services or a cloud metadata address (169.254.169.254) and use the
dashboard as a port scanner. So a ``tcp://HOST:PORT`` address is accepted only when every IPv4
address HOST resolves to lies in one of the allowed networks, and the server then dials the
address it checked (not the name again, so a DNS answer that changes cannot slip past).

The check runs when a study is saved (the model field's validator: experimenter form and admin)
and again before every connection (``resolve_robot_address``), so an address stored before the
setting existed, or before it was narrowed, is never dialled. ``"virtual"`` (the Pepper drawn in
the participant's browser) is always allowed: the server connects to nothing.

The default serves a lab LAN: the private IPv4 ranges 10.0.0.0/8, 172.16.0.0/12 and
192.168.0.0/16. Loopback (127.0.0.0/8, e.g. ``fake_pepper`` on the same machine) and link-local
(169.254.0.0/16) are refused unless listed, e.g. ``ROBOT_ALLOWED_NETWORKS=192.168.0.0/16,127.0.0.1/32``.
A lab should narrow it to its robot's subnet or address (``ROBOT_ALLOWED_NETWORKS=192.168.1.0/24``,
or ``192.168.1.20/32``; docs/security.md).

An address that is refused here, a closed port, a filtered one and a silent one answer the pages
alike (issue 21): one text (``study.lab.plays.UNREACHABLE``) and one time, ``ROBOT_CONNECT_TIMEOUT``
(``resolve_in_time`` waits out a refusal; the robot layer waits out a failed connect), so the
answers of a test play tell nothing about what listens where.
"""
from __future__ import annotations

import ipaddress
import re
import socket
import time

from django.conf import settings

DEFAULT_ROBOT_ALLOWED_NETWORKS = ("10.0.0.0/8", "172.16.0.0/12", "192.168.0.0/16")
DEFAULT_CONNECT_TIMEOUT = 5.0  # seconds; NAOqi answers a connect on a lab LAN well within this
_TCP = re.compile(r"^tcp://(?P<host>[A-Za-z0-9.\-]+):(?P<port>\d{1,5})$")


class RobotAddressRefused(ValueError):
    """The address is malformed, does not resolve, or lies outside ROBOT_ALLOWED_NETWORKS."""


def parse_networks(value: str | list | tuple) -> list[ipaddress.IPv4Network | ipaddress.IPv6Network]:
    """CIDRs (a comma-separated string or a list) as networks; ValueError names a bad entry."""
    items = value.split(",") if isinstance(value, str) else list(value)
    networks = []
    for item in (str(i).strip() for i in items):
        if not item:
            continue
        try:
            networks.append(ipaddress.ip_network(item, strict=False))
        except ValueError:
            raise ValueError(f"ROBOT_ALLOWED_NETWORKS: {item!r} is not a network in CIDR notation "
                             f"(e.g. 192.168.1.0/24)") from None
    return networks


def allowed_networks() -> list[ipaddress.IPv4Network | ipaddress.IPv6Network]:
    return parse_networks(getattr(settings, "ROBOT_ALLOWED_NETWORKS", DEFAULT_ROBOT_ALLOWED_NETWORKS))


def _addresses(host: str) -> list[str]:
    """The IPv4 addresses of ``host`` (itself when it is one); the robot layer dials IPv4."""
    try:
        return [str(ipaddress.IPv4Address(host))]
    except ValueError:
        pass
    try:
        infos = socket.getaddrinfo(host, None, socket.AF_INET, socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError, OSError):
        raise RobotAddressRefused(f"the robot's host name {host!r} does not resolve") from None
    return sorted({info[4][0] for info in infos})


def resolve_robot_address(address: str) -> str:
    """The address to dial for ``address``: ``"virtual"``, or ``tcp://IP:PORT`` with the checked
    IPv4 address. Raises :class:`RobotAddressRefused` saying why not."""
    if address == "virtual":
        return address
    match = _TCP.match(address or "")
    if match is None:
        raise RobotAddressRefused(f"{address!r} is not a robot address: expected 'virtual' or 'tcp://HOST:PORT'")
    host, port = match["host"], int(match["port"])
    if not 1 <= port <= 65535:
        raise RobotAddressRefused(f"{address!r}: the port must be 1-65535")
    networks = allowed_networks()
    ips = _addresses(host)
    for ip in ips:
        if not any(ipaddress.ip_address(ip) in net for net in networks):
            shown = host if ip == host else f"{host} ({ip})"
            raise RobotAddressRefused(
                f"the robot address {shown} is outside the networks this server may connect to "
                f"(ROBOT_ALLOWED_NETWORKS: {', '.join(map(str, networks)) or 'none'})")
    return f"tcp://{ips[0]}:{port}"


def connect_timeout() -> float:
    """How long the server waits for a robot to answer a connect (``ROBOT_CONNECT_TIMEOUT``,
    seconds), and so how long every failure to reach one takes."""
    return float(getattr(settings, "ROBOT_CONNECT_TIMEOUT", DEFAULT_CONNECT_TIMEOUT))


def resolve_in_time(address: str, seconds: float) -> str:
    """:func:`resolve_robot_address`, with a refusal raised no sooner than ``seconds`` after the
    call: as late as a connect that times out, so a refused address is not told apart by time."""
    started = time.monotonic()
    try:
        return resolve_robot_address(address)
    except RobotAddressRefused:
        time.sleep(max(0.0, started + seconds - time.monotonic()))
        raise
