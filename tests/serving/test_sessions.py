"""Sessions of one server stay apart, and a closed tab's session lets go of its memory."""

from __future__ import annotations

import urllib.request

import pytest
from served import FIND, SEND, STATUS, open_explorer, scene, wait_for_scene

from app.room import cores_hint, usable_cores
from app.scene import Scene

#: The ensemble's band's length: 0 on a page that never showed it, which holds no band.
BAND_SIZE = """() => {
  const band = Bokeh.documents[0].get_model_by_name('ensemble');
  return band ? band.data.x.length : 0;
}"""


@pytest.mark.browser
def test_two_sessions_keep_their_own_scenes(server, browser):
    a_context, a = open_explorer(browser, server)
    b_context, b = open_explorer(browser, server, "?m=20&layers=100")
    try:
        a_before, b_before = scene(a), scene(b)
        assert (a_before["m"], b_before["m"]) == ("10", "20")
        # One student steps the friction slider with the keyboard, the other types
        # nothing but sends a depth; a third change turns the ensemble on in A only.
        a.locator(".control-phi .noUi-handle").focus()
        a.keyboard.press("ArrowRight")
        wait_for_scene(a, phi="15.5")
        b.evaluate(SEND, [b.evaluate(FIND, ["layers", "Slider"]), "value", 80])
        wait_for_scene(b, layers="80")
        a.locator(".control-ensemble input").check()
        a.wait_for_function(f"() => ({STATUS[6:]}).includes('ensemble of 200 packings')",
                            timeout=60_000)
        # The link holds the ensemble's switch too.
        assert scene(a) == {**a_before, "phi": "15.5", "ensemble": "True"}
        assert scene(b) == {**b_before, "layers": "80"}
        assert a.evaluate(BAND_SIZE) == Scene().layers
        assert b.evaluate(BAND_SIZE) == 0
        assert "ensemble" not in b.evaluate(STATUS)
    finally:
        a_context.close()
        b_context.close()


@pytest.mark.browser
def test_a_closed_tab_frees_its_explorer(server, browser):
    """The server reports, after each clean-up, how many explorers are still alive."""
    server.wait_until_idle()  # the sessions of the other tests are gone
    a_context, a = open_explorer(browser, server)
    b_context, b = open_explorer(browser, server)
    try:
        a.locator(".control-ensemble input").check()  # arrays of every level held
        a.wait_for_function(f"() => ({STATUS[6:]}).includes('ensemble of 200 packings')",
                            timeout=60_000)
        mark = len(server.log())
        a_context.close()
        assert server.wait_for_closed(mark) == 1  # only B's explorer is left
        scene(b)  # B still answers
    finally:
        mark = len(server.log())
        b_context.close()
    assert server.wait_for_closed(mark) == 0


def test_a_page_whose_websocket_never_came_frees_its_explorer(server):
    """A page fetched and never drawn (a tab closed at once, a link preview; in a room
    of several processes, the page's process when the websocket reached another) has
    its session built: when that session is destroyed, its explorer goes too."""
    server.wait_until_idle()
    mark = len(server.log())
    with urllib.request.urlopen(server.url, timeout=60) as answer:
        assert answer.status == 200
    server.wait_for_log(r"session \S+ opened; 1 explorer\(s\) alive", mark)
    assert server.wait_for_closed(mark) == 0


def test_a_room_of_one_process_on_several_cores_says_how_to_use_them(server):
    """``python -m app.room`` serves from one process unless asked; on a computer of
    several cores it says, as it starts, how to serve from all of them."""
    hint = cores_hint(1, usable_cores())
    if usable_cores() > 1:
        assert hint is not None and hint in server.log()
        assert f"this computer's {usable_cores()} cores" in hint and "--num-procs 0" in hint
    else:
        assert hint is None and "--num-procs" not in server.log()
    # Asked for more processes, or with one core, it says nothing.
    assert cores_hint(2, 8) is None and cores_hint(0, 8) is None and cores_hint(1, 1) is None
