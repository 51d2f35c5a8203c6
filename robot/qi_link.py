"""The one module that imports ``qi`` (libqi, NAOqi's messaging library).

:class:`Link` is a client connection to a NAOqi robot (real or simulated) where every wait has a
timeout; :class:`Host` serves Python objects as NAOqi services; :func:`answer` lets a hosted method
reply later (or slowly) without blocking libqi's threads.
"""
from __future__ import annotations

import threading
import time
from typing import Any, Callable

import qi

from robot.base import RobotError

# libqi warns "qi.path.sdklayout: No Application was created, trying to deduce paths" on the first
# session of any process without a qi.Application (which would take over sys.argv and the
# process's signals): a line on every `manage.py play` that says nothing about the robot. Only
# that category is silenced; libqi's other warnings and errors (a lost connection, a refused
# endpoint) still print, and QI_LOG_LEVEL / QI_LOG_FILTERS work as libqi documents.
qi.logging.setFilters("-qi.path.sdklayout")


class LinkError(RobotError):
    """The robot could not be reached, dropped the connection, or did not answer in time."""


def _ms(seconds: float) -> int:
    return max(1, int(seconds * 1000))


DROP_GRACE = 0.2  # seconds a failed call waits for libqi to report a disconnection
WAIT_SLICE = 0.1  # seconds: long waits return to Python this often, so Ctrl-C and SIGTERM are handled


class Pending:
    """A call in flight (wraps a ``qi.Future``)."""

    def __init__(self, future: Any, what: str):
        self._future = future
        self.what = what

    def done(self, timeout: float = 0.0) -> bool:
        """Wait up to ``timeout`` seconds; True once the call has finished (value or error)."""
        deadline = time.monotonic() + timeout
        while True:
            remaining = deadline - time.monotonic()
            # qi's wait is one C call that signals do not interrupt: wait in slices.
            self._future.wait(_ms(min(remaining, WAIT_SLICE)) if remaining > 0 else 0)
            if remaining <= 0 or self._future.isFinished():
                return self._future.isFinished()

    def error(self) -> str | None:
        """The remote error message of a finished call, or None."""
        if self._future.isFinished() and self._future.hasError():
            return self._future.error()
        return None

    def value(self) -> Any:
        return self._future.value()

    def cancel(self) -> None:
        try:
            self._future.cancel()
        except RuntimeError:  # not cancellable once finished; nothing to do
            pass


class Link:
    """A connection to the NAOqi robot at ``url`` (``tcp://HOST:PORT``)."""

    def __init__(self, url: str, connect_timeout: float = 5.0, call_timeout: float = 5.0):
        self.url = url
        self.connect_timeout = connect_timeout
        self.call_timeout = call_timeout
        self._session: Any = None
        self._services: dict[str, Any] = {}
        self.dropped = threading.Event()  # set when libqi reports the connection gone

    @property
    def connected(self) -> bool:
        return self._session is not None and self._session.isConnected() and not self.dropped.is_set()

    def connect(self, timeout: float | None = None) -> "Link":
        """Open the connection or raise :class:`LinkError` within ``timeout`` (default
        ``connect_timeout``) seconds."""
        timeout = self.connect_timeout if timeout is None else timeout
        session = qi.Session()
        future = session.connect(self.url, _async=True)
        try:
            Pending(future, "connect").done(timeout)  # in slices: Ctrl-C is handled meanwhile
            future.value(0)
        except RuntimeError as exc:
            try:
                future.cancel()
                session.close()
            except RuntimeError:
                pass
            if "timeout" in str(exc).lower():
                raise LinkError(f"no answer from the robot at {self.url} within {timeout:g} s") from None
            raise LinkError(f"cannot connect to the robot at {self.url}: {exc}") from None
        self.dropped.clear()
        session.disconnected.connect(lambda reason: self.dropped.set())
        self._session = session
        return self

    def _service(self, name: str) -> Any:
        # A robot that has just (re)started registers its services one by one: ask again
        # until the call timeout before concluding the service is not there.
        deadline = time.monotonic() + self.call_timeout
        while name not in self._services:
            future = self._session.service(name, _async=True)
            try:
                self._services[name] = future.value(_ms(max(deadline - time.monotonic(), 0.001)))
            except RuntimeError as exc:
                if "Cannot find service" not in str(exc) or time.monotonic() > deadline:
                    raise LinkError(f"the robot at {self.url} has no service {name} or did not answer: {exc}") from None
                time.sleep(0.02)
        return self._services[name]

    def start(self, service: str, method: str, *args: Any) -> Pending:
        """Send ``service.method(*args)`` without waiting for it."""
        if not self.connected:
            raise LinkError(f"not connected to the robot at {self.url}")
        try:
            future = getattr(self._service(service), method)(*args, _async=True)
        except RuntimeError as exc:
            raise LinkError(f"{service}.{method} could not be sent to {self.url}: {exc}") from None
        return Pending(future, f"{service}.{method}")

    def call(self, service: str, method: str, *args: Any, timeout: float | None = None) -> Any:
        """``service.method(*args)``, waiting at most ``timeout`` (default ``call_timeout``) seconds."""
        timeout = self.call_timeout if timeout is None else timeout
        return self.gather([self.start(service, method, *args)], timeout)[0]

    def gather(self, pending: list[Pending], timeout: float | None = None) -> list[Any]:
        """The values of calls sent with :meth:`start`, all waited for within one ``timeout``
        (default ``call_timeout``) seconds; raises as :meth:`call` does for the first that fails."""
        timeout = self.call_timeout if timeout is None else timeout
        deadline = time.monotonic() + timeout
        for p in pending:
            if not p.done(max(deadline - time.monotonic(), 0.0)):
                for q in pending:
                    q.cancel()
                raise LinkError(f"{p.what} on {self.url}: no answer within {timeout:g} s")
        for p in pending:
            if p.error() is not None:
                # libqi may fail a call ("Service removed") just before it reports the
                # disconnection: a failed call waits that long to tell a drop from a refusal.
                self.dropped.wait(DROP_GRACE)
                if self.dropped.is_set() or self._session is None or not self._session.isConnected():
                    raise LinkError(f"connection to {self.url} lost during {p.what}: {p.error()}")
                raise RobotError(f"{p.what} on {self.url} failed: {p.error()}")
        return [p.value() for p in pending]

    def close(self) -> None:
        if self._session is not None:
            try:
                self._session.close()
            except RuntimeError:
                pass
        self._session = None
        self._services = {}


class Deferred:
    """A reply a hosted method gives later: return :attr:`future`, then call :meth:`set_value`
    or :meth:`set_error` from any thread."""

    def __init__(self) -> None:
        self._promise = qi.Promise()
        self.future = self._promise.future()
        self._done = threading.Lock()
        self._finished = False

    def _once(self) -> bool:
        with self._done:
            if self._finished:
                return False
            self._finished = True
            return True

    def set_value(self, value: Any = None) -> None:
        if self._once():
            self._promise.setValue(value)

    def set_error(self, message: str) -> None:
        if self._once():
            self._promise.setError(message)


def answer(fn: Callable[[], Any], where: str, latency: float = 0.0) -> Any:
    """Run ``fn`` for a hosted method and reply with its value, after ``latency`` seconds.

    An exception becomes a NAOqi-style error ``"where: message"``; ``fn`` may itself return a
    :class:`Deferred` to reply when a long task ends."""
    reply = Deferred()

    def run() -> None:
        try:
            value = fn()
        except Exception as exc:  # any failure is the remote caller's error, as in NAOqi
            reply.set_error(f"{where}: {exc}")
            return
        if isinstance(value, Deferred):
            value.future.then(lambda f: reply.set_error(f.error()) if f.hasError() else reply.set_value(f.value()))
        else:
            reply.set_value(value)

    if latency > 0:
        timer = threading.Timer(latency, run)
        timer.daemon = True
        timer.start()
    else:
        run()
    return reply.future


class Host:
    """A libqi server: ``listen(url)`` then ``register(name, obj)`` serves ``obj``'s public
    methods as a NAOqi service. :meth:`drop` closes every client connection and listens again
    on the same endpoint, as a robot that went away and came back."""

    def __init__(self) -> None:
        self._session: Any = None
        self._services: dict[str, Any] = {}
        self.endpoint = ""

    def listen(self, url: str) -> str:
        self._session = qi.Session()
        try:
            self._session.listenStandalone(url)
        except RuntimeError as exc:
            raise RobotError(f"cannot listen on {url}: {exc}") from None
        # tcp://127.0.0.1:0 picks a free port: report the one actually bound.
        self.endpoint = next((e for e in self._session.endpoints() if e.startswith("tcp://")), url)
        for name, obj in self._services.items():
            self._session.registerService(name, obj)
        return self.endpoint

    def register(self, name: str, obj: Any) -> None:
        self._services[name] = obj
        if self._session is not None:
            self._session.registerService(name, obj)

    def drop(self) -> None:
        """Disconnect every client now, then accept new connections again."""
        self._session.close()
        for _ in range(50):  # the port is free again within milliseconds; retry briefly
            try:
                self.listen(self.endpoint)
                return
            except RobotError:
                time.sleep(0.02)
        raise RobotError(f"could not listen again on {self.endpoint}")

    def close(self) -> None:
        if self._session is not None:
            self._session.close()
            self._session = None
