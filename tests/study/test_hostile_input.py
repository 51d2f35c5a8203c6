"""Hostile input against every route of the site (issue 20): NUL bytes, huge strings, deep JSON,
wrong types, out-of-range numbers and format specs get a 4xx answer with a message, and nothing
is stored, on SQLite and on PostgreSQL (bin/test runs this module on both; so does
``DATABASE_URL=postgres://... pytest tests/study/test_hostile_input.py``).

The routes come from the URL configuration itself: every route must be listed below as a form,
a JSON endpoint or a route without input, so a new endpoint cannot be forgotten.
"""
from __future__ import annotations

import json
from urllib.parse import quote

import pytest
from django.apps import apps
from django.contrib.auth import get_user_model
from django.test import Client
from django.urls import URLPattern, URLResolver, get_resolver

from study import protocol
from study.experimenter.forms import (DeleteTestParticipantsForm, ExclusionForm, ParticipantBatchForm, PreviewForm,
                                     StudyForm)
from study.models import Participant, Study, Trial
from study.online.forms import OnlineSettingsForm
from study.participant.plan import create_participants, start_participant
from study.participant.steps import HANDLERS, trial_of
from study.security.input_guard import MAX_JSON_DEPTH
from study.wording.forms import StudyWordingForm
from tests.study.conftest import SMALL
from tests.study.experimenter_helpers import login_client
from tests.study.factories import create_study
from tests.study.helpers import answers_for, play_all, run_to

pytestmark = pytest.mark.django_db

BROWSER = "Mozilla/5.0 (X11; Linux x86_64) AppleWebKit/537.36 (KHTML, like Gecko) Chrome/131.0 Safari/537.36"

# The hostile values, each as a form field would carry it.
HOSTILE = {
    "nul": "ab\x00cd",
    "huge": "x" * 100_000,
    "deep_json": "[" * 5_000 + "]" * 5_000,
    "wrong_type": "not-a-number",
    "out_of_range": "-99999999999999999999999",
    "format_spec": "{n:>100000000}{0!r}%(x)s{sliders.__class__}",
}
# And as a JSON value: strings, and values of the wrong JSON type or range.
HOSTILE_JSON = {
    **HOSTILE,
    "list": ["start"],
    "object": {"$gt": 0},
    "null": None,
    "float": 1e308,
    "negative": -1,
    "too_large": 2**80,
    "bool": True,
}

# Routes that take input, by URL name: a form (its fields, given the test's objects) ...
FORMS = {
    "login": lambda o: ["username", "password"],
    "experimenter:study_create": lambda o: list(StudyForm(instance=Study(owner=o["owner"])).fields),
    "experimenter:participants_create": lambda o: list(ParticipantBatchForm().fields),
    "experimenter:participant_detail": lambda o: list(ExclusionForm(instance=o["participant"]).fields),
    "experimenter:robot_test_play": lambda o: ["animation"],
    "experimenter:online_settings": lambda o: list(OnlineSettingsForm(instance=o["study"]).fields),
    "experimenter:study_wording": lambda o: list(StudyWordingForm(study=o["study"]).fields),
    "experimenter:preview": lambda o: list(PreviewForm().fields),
    "experimenter:delete_test_participants": lambda o: list(DeleteTestParticipantsForm().fields),
    "visibility_beacon": lambda o: ["state"],
    "study:join": lambda o: ["checked", "webgl2", "module_worker", "width", "height"],
    # The participant's pages: tested field by field below, on every kind of step.
    "study:participant": lambda o: ["step", "trial"],
}
# ... or JSON (tested key by key below) ...
JSON_ENDPOINTS = {"study:play"}
# ... and the routes without input of their own: the universal checks (NUL, deep JSON) only.
NO_INPUT = {
    "logout": "a button: it logs out whatever is posted",
    "experimenter:study_list": "a page (GET)",
    "experimenter:study_detail": "the dashboard page (GET)",
    "experimenter:dashboard_json": "the dashboard's poll (GET)",
    "experimenter:dashboard_plot": "an SVG (GET)",
    "experimenter:participant_links": "a page or CSV (GET)",
    "experimenter:export": "the zip (GET)",
    "experimenter:checklist": "a page (GET)",
    "lab_robot:twin": "a page (GET)",
    "lab_robot:twin_state": "the twin's poll (GET)",
    "robot:virtual": "the robot layer's page (GET)",
    "robot:viewer": "the robot layer's page (GET)",
    "robot:animation_json": "an animation (GET)",
    "favicon": "an icon (GET)",
    "landing": "a page (GET)",
    "study:start": "the Start button: draws the plan once, whatever is posted",
    "study:animation": "an animation (GET)",
    "study:heartbeat": "a ping: it reads nothing posted",
}
# Django's admin is Django's own (staff only); the model validators hold there as well.
SKIPPED_PREFIXES = ("admin/",)


@pytest.fixture(autouse=True)
def no_guess_limit(settings):
    """Hostile codes in paths count as code guesses (study.security.ratelimit): lift the limit
    here, and forget the count afterwards so that no later test of the process is refused."""
    from django.core.cache import cache

    settings.CODE_GUESS_LIMIT = 10**9
    cache.clear()
    yield
    cache.clear()


def routes() -> dict[str, str]:
    """URL name -> route text of every route of the URL configuration (admin left out)."""
    found = {}

    def walk(patterns, prefix: str, namespace: str) -> None:
        for p in patterns:
            text = prefix + str(p.pattern)
            if text.startswith(SKIPPED_PREFIXES):
                continue
            if isinstance(p, URLResolver):
                ns = ":".join(x for x in (namespace, p.namespace) if x)
                walk(p.url_patterns, text, ns)
            elif isinstance(p, URLPattern):
                found[":".join(x for x in (namespace, p.name) if x)] = text

    walk(get_resolver().url_patterns, "", "")
    return found


@pytest.fixture
def world(stimuli):
    """An experimenter's study with a started participant (the consent page), an open-link
    study, and a logged-in client."""
    study = create_study(counts=SMALL)
    online = create_study(name="online-study", counts=SMALL, open_link=True, participant_cap=5)
    participant = start_participant(create_participants(study, 1)[0])
    trial = participant.trials.filter(kind=Trial.Kind.RATING).first()
    return {"owner": study.owner, "study": study, "online": online, "participant": participant, "trial": trial,
            "client": login_client(study.owner.username, HTTP_USER_AGENT=BROWSER)}


def url_of(name: str, route: str, o: dict, hostile_param: str | None = None) -> str:
    """The route with its parameters filled from the test's objects (one of them hostile)."""
    values = {"name": o["online"].name if name == "study:join" else o["study"].name,
              "code": o["participant"].code, "trial": str(o["trial"].pk), "index": "0",
              "kind": "completion", "animation_id": "Happy_4"}
    path = route
    for key, value in values.items():
        for converter in ("slug", "str", "int"):
            token = f"<{converter}:{key}>"
            if token in path:
                path = path.replace(token, quote(hostile_param if hostile_param is not None else value, safe=""))
                hostile_param = None  # one parameter hostile at a time
    return "/" + path


def snapshot() -> dict:
    """Every row of the study app and the accounts, minus when a page was last seen (a request
    is not an answer): what a refused request must leave as it was."""
    rows = {}
    for model in [*apps.get_app_config("study").get_models(), get_user_model()]:
        pk = model._meta.pk.attname  # not always "id": a served animation is keyed by its stimulus
        values = sorted(model.objects.values(), key=lambda r: r[pk])
        for r in values:
            r.pop("last_seen_at", None)
            r.pop("last_login", None)
        rows[model.__name__] = values
    return rows


def assert_refused(response, what: str) -> None:
    """A 4xx answer with a message in its body."""
    assert 400 <= response.status_code < 500, f"{what}: {response.status_code} {response.content[:300]!r}"
    body = b"".join(response.streaming_content) if response.streaming else response.content
    assert len(body.strip()) > 0, f"{what}: no message"


def test_every_route_is_classified():
    """Each route of the URL configuration is a form, a JSON endpoint or a route without input
    here, so the hostile inputs reach every one; a name listed here that is no route fails too."""
    names = set(routes())
    listed = set(FORMS) | JSON_ENDPOINTS | set(NO_INPUT)
    assert names - listed == set(), f"routes not covered by the hostile-input tests: {sorted(names - listed)}"
    assert listed - names == set(), f"listed but not routes: {sorted(listed - names)}"


UNIVERSAL = ["nul_in_path", "nul_in_query", "nul_in_cookie", "deep_json_body", "nul_json_body", "nul_in_field"]


@pytest.mark.parametrize("attack", UNIVERSAL)
def test_nul_bytes_and_deep_json_are_refused_on_every_route(world, attack):
    """A NUL byte in a path parameter, a query parameter, a cookie, a form field or a JSON
    string, and JSON nested deeper than MAX_JSON_DEPTH (here 100,000 deep), get 400 with the
    reason on every route, GET or POST, and nothing is stored."""
    before = snapshot()
    deep = "[" * 100_000 + "]" * 100_000
    for name, route in routes().items():
        client = world["client"]
        if attack == "nul_in_path":
            if "<" not in route:
                continue
            response = client.get(url_of(name, route, world, hostile_param="ab\x00cd"))
        elif attack == "nul_in_query":
            response = client.get(url_of(name, route, world) + "?next=%00&PROLIFIC_PID=x%00")
        elif attack == "nul_in_cookie":
            client.cookies["sessionid"] = "abc\x00def"
            response = client.get(url_of(name, route, world))
            client.cookies.pop("sessionid")
            world["client"] = login_client(world["owner"].username, HTTP_USER_AGENT=BROWSER)
        elif attack == "deep_json_body":
            response = client.post(url_of(name, route, world), deep, content_type="application/json")
        elif attack == "nul_json_body":
            response = client.post(url_of(name, route, world), json.dumps({"event": "start", "reason": "a\x00"}),
                                   content_type="application/json")
        else:
            response = client.post(url_of(name, route, world), {"state": "hidden\x00", "step": "0\x00"})
        assert_refused(response, f"{attack} on {name}")
        assert response.status_code == 400, f"{attack} on {name}: {response.status_code}"
        assert b"NUL" in response.content or b"nested too deeply" in response.content, (name, response.content[:200])
    assert snapshot() == before


@pytest.mark.parametrize("kind", ["huge", "format_spec", "out_of_range", "deep_json"])
def test_hostile_path_parameters_are_refused_on_every_route(world, kind):
    """A route's parameter (study name, participant code, trial, index, plot kind, animation id)
    replaced by a huge string, a format spec, an out-of-range number or a deep bracket string
    answers 4xx with a message (not found or not matched), on GET and POST, and nothing is stored."""
    before = snapshot()
    for name, route in routes().items():
        if "<" not in route:
            continue
        url = url_of(name, route, world, hostile_param=HOSTILE[kind])
        for method in (world["client"].get, world["client"].post):
            assert_refused(method(url), f"{kind} in the path of {name}")
    assert snapshot() == before


@pytest.mark.parametrize("kind", sorted(HOSTILE))
def test_every_form_refuses_hostile_values_in_all_its_fields(world, kind):
    """Each form endpoint posted with the hostile value in every one of its fields (and in the
    join link's id) answers 4xx with a message, and nothing is stored."""
    value = HOSTILE[kind]
    before = snapshot()
    for name, fields in FORMS.items():
        route = routes()[name]
        data = {field: value for field in fields(world)}
        url = url_of(name, route, world)
        if name == "study:join":
            url += "?" + "&".join(f"{p}={quote(value)}" for p in protocol.RECRUITMENT_PRESETS["prolific"])
        client = Client(HTTP_USER_AGENT=BROWSER) if name == "login" else world["client"]
        response = client.post(url, data)
        assert_refused(response, f"{kind} in every field of {name}")
    assert snapshot() == before


STEP_KINDS = ["consent", "demographics", "watch", "godspeed", "rate", "likert"]


@pytest.mark.parametrize("step_kind", STEP_KINDS)
def test_every_participant_field_refuses_each_hostile_value(world, step_kind):
    """On each kind of participant step, a valid answer with one field (step, trial or an
    answer) replaced by a hostile value answers 400 with a message and stores nothing; the
    valid answer itself is then stored (so the refusals were not for another reason)."""
    participant = world["participant"]
    client = Client(HTTP_USER_AGENT=BROWSER)
    run_to(client, participant, step_kind)
    participant.refresh_from_db()
    valid = answers_for(participant)  # records the plays the step needs first
    trial = trial_of(participant, participant.current_step)
    if step_kind == "rate":
        play_all(participant, trial, "rating")
    before = snapshot()
    page = f"/p/{participant.code}/"
    form_fields = list(HANDLERS[step_kind].form().fields)
    for field in sorted(set(valid) | set(form_fields)):
        for kind, value in HOSTILE.items():
            if field == "trial" and trial is None:
                continue  # a step outside trials reads no trial field
            response = client.post(page, {**valid, field: value})
            assert_refused(response, f"{kind} in {field} of {step_kind}")
            assert response.status_code == 400, f"{kind} in {field} of {step_kind}: {response.status_code}"
    assert snapshot() == before
    assert client.post(page, valid).status_code == 302
    participant.refresh_from_db()
    assert participant.step == valid["step"] + 1


BOOLEAN_KEYS = ("completed", "tab_hidden")


def test_the_play_endpoint_refuses_each_hostile_value_in_each_key(world):
    """POST /p/CODE/play/: a hostile body (not an object), or a valid start, end or start with
    the previous play's end with one key replaced by a hostile JSON value, answers 4xx with a
    message and stores nothing; the valid bodies are then accepted."""
    participant = world["participant"]
    client = Client(HTTP_USER_AGENT=BROWSER)
    run_to(client, participant, "rate")
    trial = trial_of(participant, participant.current_step)
    url = f"/p/{participant.code}/play/"
    opened = client.post(url, {"event": "start", "trial": trial.pk, "index": 0}, content_type="application/json")
    play = opened.json()["play"]
    before = snapshot()
    start = {"event": "start", "trial": trial.pk, "index": 0}
    end = {"event": "end", "play": play, "completed": False, "tab_hidden": False, "reason": "stopped"}
    chained = {**start, "ended": {k: v for k, v in end.items() if k != "event"}}
    for kind, value in HOSTILE_JSON.items():
        response = client.post(url, json.dumps(value), content_type="application/json")
        assert_refused(response, f"{kind} as the body")
        for body, keys in ((start, ["event", "trial", "index"]), (end, ["play", "completed", "tab_hidden", "reason"]),
                           (chained, ["ended"])):
            for key in keys:
                if isinstance(value, bool) and key in BOOLEAN_KEYS:
                    continue  # true is a valid value there
                response = client.post(url, json.dumps({**body, key: value}), content_type="application/json")
                assert_refused(response, f"{kind} in {key} of a {body['event']}")
        for key in ["play", "completed", "tab_hidden", "reason"]:
            if isinstance(value, bool) and key in BOOLEAN_KEYS:
                continue
            hostile_end = {**chained, "ended": {**chained["ended"], key: value}}
            response = client.post(url, json.dumps(hostile_end), content_type="application/json")
            assert_refused(response, f"{kind} in ended.{key}")
    response = client.post(url, "event=start", content_type="application/x-www-form-urlencoded")
    assert_refused(response, "a form body")
    assert snapshot() == before
    assert client.post(url, json.dumps(end), content_type="application/json").status_code == 200


def test_json_depth_bound_admits_the_sites_own_bodies(world):
    """The depth bound refuses a body one level deeper than MAX_JSON_DEPTH and admits the
    page's own bodies (an object with one nested object)."""
    from study.security.input_guard import InputRefused, check_json_body

    nested: object = 0
    for _ in range(MAX_JSON_DEPTH):
        nested = [nested]
    check_json_body(json.dumps(nested).encode())
    with pytest.raises(InputRefused, match="nested too deeply"):
        check_json_body(json.dumps([nested]).encode())
    check_json_body(json.dumps({"event": "start", "ended": {"play": 1, "completed": True}}).encode())


@pytest.mark.parametrize("name", ["new", "login", "logout"])
def test_a_study_name_that_shadows_a_route_is_refused(world, name):
    """The new-study form refuses the names of fixed /experimenter/ routes with a message
    naming them (400), and creates no study."""
    form = {"name": name, "robot_address": "virtual", "seed": 1, "consent_text": "ok",
            "godspeed_animations": 2, "practice_trials": 1, "trials_per_cell": 1}
    before = Study.objects.count()
    response = world["client"].post("/experimenter/new/", form)
    assert response.status_code == 400 and b"cannot be a study&#x27;s name" in response.content
    assert Study.objects.count() == before
    assert world["client"].post("/experimenter/new/", {**form, "name": f"{name}-study"}).status_code == 302


@pytest.mark.parametrize("field, value, message", [
    ("participant_cap", 2147483647, "less than or equal to 100000"),
    ("abandon_after_minutes", 2147483647, "less than or equal to 10080"),
    ("abandon_after_minutes", 0, "greater than or equal to 1"),
])
def test_integer_settings_have_sane_bounds(world, field, value, message):
    """The online settings refuse a cap or an abandonment time beyond its bound (400, the
    field's message) and keep the stored value."""
    study = world["study"]
    data = {"open_link": "on", "participant_cap": 10, "preset": "prolific", "abandon_after_minutes": 120,
            "completion_url": "", "completion_code": "", "attention_checks": 0, field: value}
    response = world["client"].post(f"/experimenter/{study.name}/online/", data)
    assert response.status_code == 400 and message in response.content.decode()
    study.refresh_from_db()
    assert getattr(study, field) == Study._meta.get_field(field).default


def test_a_stored_abandonment_beyond_the_bound_does_not_break_the_export(world):
    """A study stored with abandon_after_minutes = 2**31 - 1 (before the bound) exports and
    takes arrivals without an OverflowError."""
    online = world["online"]
    Study.objects.filter(pk=online.pk).update(abandon_after_minutes=2147483647)
    response = world["client"].get(f"/experimenter/{world['study'].name}/export.zip")
    assert response.status_code == 200
    online.refresh_from_db()
    from study.online.recruitment import free_abandoned
    assert free_abandoned(online) == 0


def test_counts_have_an_upper_bound(world):
    """A count beyond MAX_COUNT is refused by the model's validator, naming the bound."""
    from django.core.exceptions import ValidationError

    study = world["study"]
    study.counts = {"trials_per_cell": protocol.MAX_COUNT + 1}
    with pytest.raises(ValidationError, match=f"from 1 to {protocol.MAX_COUNT}"):
        study.full_clean()
    assert Participant.objects.filter(study=study).count() == 1
