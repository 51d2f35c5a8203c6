"""The site's own pages: the landing page at / and the favicon."""
from __future__ import annotations

import pytest
from django.test import Client

from tests.study.experimenter_helpers import login_client

pytestmark = pytest.mark.django_db


def test_landing_page_says_what_this_is_and_where_each_visitor_goes():
    """/ is a small page (not Django's 404 with the URL list): what the tool is, the experimenter
    login, and that participants use the link they were given."""
    response = Client().get("/")
    page = response.content.decode()
    assert response.status_code == 200
    assert "Pepper" in page and "use the link you were given" in page
    assert 'href="/experimenter/login/"' in page and "URLconf" not in page


def test_landing_page_leads_a_logged_in_experimenter_to_their_studies():
    """Logged in, the landing page links the experimenter's studies and the animation viewer."""
    page = login_client("alice").get("/").content.decode()
    assert 'href="/experimenter/"' in page and 'href="/robot/viewer/"' in page and "alice" in page


def test_favicon_is_served():
    """/favicon.ico (what a browser asks for on a page that names no icon) leads to the SVG icon,
    which the static files serve; the site's pages name it."""
    response = Client().get("/favicon.ico")
    assert response.status_code == 302 and response["Location"].endswith("site/favicon.svg")
    assert 'rel="icon"' in Client().get("/").content.decode()
    assert 'rel="icon"' in Client().get("/experimenter/login/").content.decode()
    from django.contrib.staticfiles import finders

    assert finders.find("site/favicon.svg").endswith("study/static/site/favicon.svg")
