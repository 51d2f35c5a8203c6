"""gunicorn's access log without platform ids (config.access_log, issue 21), and the proxy hops
taken from the environment (config.proxy)."""
from __future__ import annotations

import datetime
import logging
from types import SimpleNamespace

import pytest
from gunicorn.config import Config

from config.access_log import PLATFORM_PARAMETERS, RedactingLogger, redact
from config.proxy import proxy_hops
from study import protocol

PID, SESSION = "5f1e2d3c4b5a697887766554", "sess-9f8e7d"


def test_every_presets_parameter_is_redacted_anywhere():
    """Each parameter of every recruitment preset is on the redaction list, and its value is
    replaced wherever it appears in a URL; other parameters stay."""
    names = {n for preset in protocol.RECRUITMENT_PRESETS.values() for n in preset}
    assert names <= set(PLATFORM_PARAMETERS)
    for name in names:
        line = f"GET /p/abc/?keep=1&{name}=secret-value&other=2 HTTP/1.1"
        assert redact(line) == f"GET /p/abc/?keep=1&{name}=REDACTED&other=2 HTTP/1.1"


def test_every_value_of_an_open_link_query_is_redacted():
    """On /s/NAME/join/ every query value is redacted, whatever names the study's link uses
    (a study may name its own id parameters)."""
    assert redact("POST /s/demo/join/?my_panel_id=77123&x=y HTTP/1.1") == \
        "POST /s/demo/join/?my_panel_id=REDACTED&x=REDACTED HTTP/1.1"
    assert redact(f"https://study.example.org/s/demo/join?PROLIFIC_PID={PID}") == \
        "https://study.example.org/s/demo/join?PROLIFIC_PID=REDACTED"
    assert redact("GET /p/CODE/ HTTP/1.1") == "GET /p/CODE/ HTTP/1.1"


def test_the_logger_writes_no_id_in_any_atom(caplog):
    """RedactingLogger's access line, in the combined format with the query string and a
    Referer, carries no id or session value."""
    cfg = Config()
    cfg.set("accesslog", "-")
    cfg.set("access_log_format", '%(h)s "%(r)s" %(s)s q=%(q)s "%(f)s" %({referer}i)s %({query_string}e)s')
    logger = RedactingLogger(cfg)
    query = f"PROLIFIC_PID={PID}&STUDY_ID=st1&SESSION_ID={SESSION}"
    referer = f"https://study.example.org/s/demo/join/?{query}"
    environ = {"REQUEST_METHOD": "POST", "RAW_URI": f"/s/demo/join/?{query}", "SERVER_PROTOCOL": "HTTP/1.1",
               "PATH_INFO": "/s/demo/join/", "QUERY_STRING": query, "REMOTE_ADDR": "127.0.0.1",
               "HTTP_REFERER": referer}
    resp = SimpleNamespace(status="302 Found", sent=0, headers=[("Location", "/p/CODE/")])
    req = SimpleNamespace(headers=[("REFERER", referer)])
    lines = []
    handler = logging.Handler()
    handler.emit = lambda record: lines.append(record.getMessage())
    logger.access_log.addHandler(handler)
    logger.access(resp, req, environ, datetime.timedelta(milliseconds=12))
    assert len(lines) == 1
    assert PID not in lines[0] and SESSION not in lines[0] and "st1" not in lines[0]
    # the request line, the query string, the Referer atom, the Referer header and the environ's query
    assert lines[0].count("PROLIFIC_PID=REDACTED") == 5


@pytest.mark.parametrize("environ,hops,noted", [
    ({}, 0, False),
    ({"BEHIND_PROXY": "true"}, 1, True),
    ({"BEHIND_PROXY": "true", "CODE_GUESS_PROXY_HOPS": "2"}, 2, False),
    ({"BEHIND_PROXY": "true", "CODE_GUESS_PROXY_HOPS": "0"}, 0, False),
    ({"CODE_GUESS_PROXY_HOPS": "1"}, 1, False),
])
def test_behind_a_proxy_without_a_hop_count_one_hop_is_taken_and_said(environ, hops, noted):
    """BEHIND_PROXY=true without CODE_GUESS_PROXY_HOPS trusts one hop and returns the note the
    server logs at start; an explicit count (0 included) is taken as given, silently."""
    got, note = proxy_hops(environ)
    assert got == hops and (note is not None) == noted
    if noted:
        assert "trusting 1 proxy hop" in note and "CODE_GUESS_PROXY_HOPS" in note


@pytest.mark.parametrize("bad", ["abc", "-1", "11", "1.5"])
def test_a_bad_hop_count_is_refused_naming_the_variable(bad):
    """A hop count that is not a whole number from 0 to 10 stops the settings with its name."""
    with pytest.raises(ValueError, match="CODE_GUESS_PROXY_HOPS must be a whole number"):
        proxy_hops({"CODE_GUESS_PROXY_HOPS": bad})


def test_the_gunicorn_config_logs_the_note_at_start(monkeypatch):
    """config/gunicorn.conf.py names the redacting logger and logs the proxy note once at start."""
    import runpy

    from pathlib import Path

    conf = runpy.run_path(str(Path(__file__).resolve().parents[1] / "config" / "gunicorn.conf.py"))
    assert conf["logger_class"] == "config.access_log.RedactingLogger"
    said = []
    server = SimpleNamespace(log=SimpleNamespace(warning=said.append))
    monkeypatch.delenv("CODE_GUESS_PROXY_HOPS", raising=False)
    monkeypatch.setenv("BEHIND_PROXY", "true")
    conf["on_starting"](server)
    assert len(said) == 1 and "trusting 1 proxy hop" in said[0]
    monkeypatch.setenv("CODE_GUESS_PROXY_HOPS", "1")
    conf["on_starting"](server)
    assert len(said) == 1  # a count given: nothing to say
