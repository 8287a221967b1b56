"""A session built off the event loop is the one Bokeh builds on it: the same page, the
same picture, the same refusals, from the room served both ways."""

from __future__ import annotations

import json
import re
from collections import Counter
from collections.abc import Iterator

import pytest
from served import Client, Server, model_in, start_server, stop_server
from tornado.httpclient import AsyncHTTPClient

from app.session_build import BUILD_ON_LOOP_ENV
from tests.harness import run_on_own_loop

#: Links of a default scene, one the explorer corrects (m = 0), and one with settings.
LINKS = ["", "?m=0&phi=20", "?load=uniform&ensemble=true&packings=2&layers=400"]
#: What a model shows: its words, values, titles and ranges.
SHOWN = ("text", "value", "title", "label", "labels", "start", "end", "active", "data")
#: The solve's times, the one thing that differs between two builds of a page.
TIMING = re.compile(r"\b\d+(\.\d+)? ms\b")
#: A model's id (a process numbers its models in the order it makes them), and the
#: name Panel gives an object (its class and a count of the objects made before).
MODEL_ID = re.compile(r"\bp\d+\b")
PANEL_NAME = re.compile(r"\b([A-Z][A-Za-z]*)\d{5}\b")


@pytest.fixture(scope="module")
def on_loop(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    srv = start_server(tmp_path_factory.mktemp("on-loop") / "server.log",
                       env={BUILD_ON_LOOP_ENV: "1"})
    yield srv
    stop_server(srv)


def page_of(models: dict[str, dict]) -> tuple[Counter, list[tuple[str, str, str]]]:
    """The kinds of a page's models, and what each shows, the solve's time left out."""
    kinds = Counter(model["name"] for model in models.values())
    shown = sorted(
        (model["name"], key, PANEL_NAME.sub(r"\1#", MODEL_ID.sub("p", TIMING.sub("T ms", json.dumps(
            value, sort_keys=True)))))
        for model in models.values()
        for key, value in model.get("attributes", {}).items() if key in SHOWN)
    return kinds, shown


async def _page(server: Server, link: str) -> tuple[Counter, list[tuple[str, str, str]]]:
    tab = await Client.open(server, link)
    try:
        return page_of(await tab.document())
    finally:
        tab.close()


async def _answers(server: Server) -> list[str]:
    """What the page says to a value past a control's bounds, then to one within them."""
    tab = await Client.open(server)
    try:
        models = await tab.document()
        said = []
        for name, value, expect in (("m", 1e9, "Refused: m must"),
                                    ("phi", 21.0, "phi=21&")):
            await tab.patch({"kind": "ModelChanged", "model": {"id": model_in(
                models, name, "Slider")}, "attr": "value", "new": value})
            patch = await tab.wait_for(expect)
            # Model ids count the models a process has made: not the same in two.
            said.append(MODEL_ID.sub("p", TIMING.sub("T ms", patch[patch.index(expect):][:200])))
        return said
    finally:
        tab.close()


@pytest.mark.parametrize("link", LINKS)
def test_a_page_built_off_the_loop_is_the_page_built_on_it(server, on_loop, link):
    off, on = (run_on_own_loop(_page(srv, link)) for srv in (server, on_loop))
    assert off[0] == on[0]  # the same models
    assert off[1] == on[1]  # showing the same


def test_a_page_built_off_the_loop_refuses_and_redraws_as_one_built_on_it(server, on_loop):
    off, on = (run_on_own_loop(_answers(srv)) for srv in (server, on_loop))
    assert off == on
    assert "got 1000000000.0. The picture still shows m = 10." in off[0]


#: The log line of a session whose page was made ahead of its tab (``app.made_ahead``).
MADE_AHEAD = re.compile(r"granpack: session \S+ opened; [^\n]*?(, its page made ahead)?$", re.M)


def made_ahead(server: Server, after: int = 0) -> list[bool]:
    """For each session the server opened past character ``after`` of its log, in turn:
    whether its page was made ahead of its tab."""
    return [bool(found.group(1)) for found in MADE_AHEAD.finditer(server.log(), after)]


@pytest.mark.parametrize("link", LINKS)
def test_the_next_tab_of_a_link_gets_its_page_made_ahead_and_the_same_page(
        server, on_loop, link):
    mark = len(server.log())
    first, second = (run_on_own_loop(_page(server, link)) for _ in range(2))
    assert made_ahead(server, mark)[-1]  # the second was made while the first was shown
    on = run_on_own_loop(_page(on_loop, link))
    assert first[0] == second[0] == on[0]
    assert first[1] == second[1] == on[1]
    assert not any(made_ahead(on_loop))  # pages built on the loop are made when asked


def test_a_page_made_ahead_refuses_and_redraws_as_one_built_on_it(server, on_loop):
    mark = len(server.log())
    run_on_own_loop(_answers(server))
    ahead = run_on_own_loop(_answers(server))
    assert made_ahead(server, mark)[-1]
    assert ahead == run_on_own_loop(_answers(on_loop))


def test_a_new_room_makes_the_default_page_ahead_of_its_first_tab(tmp_path):
    """The page of the default link is made once the server starts, before any tab; a
    tab of another link then has its own made when it asks."""
    srv = start_server(tmp_path / "server.log")
    try:
        run_on_own_loop(_page(srv, ""))
        run_on_own_loop(_page(srv, "?m=12"))
        assert made_ahead(srv) == [True, False]
    finally:
        stop_server(srv)


async def _stylesheets(server: Server, remade: bool) -> list[str]:
    """The stylesheets of a page's document: of the session its page load made, or
    (``remade``) of the one its websocket made again after that one expired unused, as
    the other process of a room of two makes it."""
    token = await Client.token(server.url)
    if remade:
        server.wait_for_closed(len(server.log()))
    tab = await Client.connect(server.url, token)
    try:
        models = await tab.document()
    finally:
        tab.close()
    return [model["attributes"]["url"] for model in models.values()
            if model["name"] == "ImportedStyleSheet"]


@pytest.mark.parametrize("remade", [False, True], ids=["page's session", "remade"])
def test_every_stylesheet_of_a_page_is_the_servers_own(server, remade):
    urls = run_on_own_loop(_stylesheets(server, remade))
    assert len(urls) >= 5  # Panel's themes and its widgets' sheets
    assert all(url.startswith("static/extensions/panel/") for url in urls), urls


async def _html(server: Server) -> tuple[list[str], int]:
    """The scripts and stylesheets a page's HTML loads, and the roots it places."""
    page = (await AsyncHTTPClient().fetch(server.url, request_timeout=60)).body.decode()
    loads = re.findall(r'<(?:script|link)[^>]*(?:src|href)="([^"]*)"', page)
    roots = re.search(r'"root_ids":\s*\[([^\]]*)\]', page).group(1).count(",") + 1
    return loads, roots


def test_a_page_built_after_its_html_is_sent_the_html_of_one_built_before(server, on_loop):
    """The HTML goes out before the page is built: it must still load every script the
    page needs and place as many roots."""
    after, before = (run_on_own_loop(_html(srv)) for srv in (server, on_loop))
    assert after == before
    assert any("panel.min.js" in url for url in after[0])  # the extensions' scripts too


async def _before_the_document(server: Server) -> tuple[list[str], int, str]:
    """What a tab's websocket, connected as soon as its page's HTML came (while the page
    was still building), receives before its document: the kinds of the messages; then
    the document's count of roots, and the patch of a phi move in a tab opened after."""
    tab = await Client.open(server)
    try:
        await tab.send("PULL-DOC-REQ", {})
        kinds = []
        while True:
            header, content = await tab.receive()
            if header["msgtype"] == "PULL-DOC-REPLY":
                break
            kinds.append(header["msgtype"])
        models = json.loads(content)["doc"]["roots"]
        tab.close()
        tab = await Client.open(server)
        found = await tab.document()
        await tab.patch({"kind": "ModelChanged", "model": {"id": model_in(found, "phi", "Slider")},
                         "attr": "value", "new": 21.0})
        return kinds, len(models), await tab.wait_for("phi=21&")
    finally:
        tab.close()


def test_a_tab_connected_while_its_page_builds_is_sent_its_page_once(server):
    """The page goes to a websocket that came during the build in the pull's answer only,
    not also as the patch that added its root; and once built, its changes are sent."""
    kinds, roots, moved = run_on_own_loop(_before_the_document(server))
    assert kinds == []  # no PATCH-DOC of the page's roots before the document
    assert roots >= 1
    assert "phi=21&" in moved


def test_a_served_page_holds_the_bokeh_models_the_readme_counts(server):
    """The document a new tab of the default link pulls has as many models as the README
    says a new page holds, in every place it says so."""
    from tests.test_readme_numbers import PROSE, said

    kinds, _ = run_on_own_loop(_page(server, ""))
    counted = int(said(r"a new page holds (\d+) Bokeh models").group(1))
    assert counted == sum(kinds.values())
    assert set(re.findall(r"its (\d+) models", PROSE)) == {str(counted)}
