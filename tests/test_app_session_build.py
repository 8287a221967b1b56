"""A page serialised on the build worker is what its first pull would have serialised."""

from __future__ import annotations

import json

from bokeh.core.json_encoder import serialize_json
from bokeh.document import Document
from bokeh.models import ColumnDataSource, Div
from bokeh.protocol import Protocol

from app.session_build import serialise_ahead


def page() -> tuple[Document, Div]:
    doc = Document()
    words = Div(text="before")
    doc.add_root(words)
    doc.add_root(ColumnDataSource(data={"x": list(range(50))}))
    return doc, words


def pulled(doc: Document) -> dict:
    """The document as Bokeh's answer to a page's pull of it carries it."""
    reply = Protocol().create("PULL-DOC-REPLY", "request", doc)
    return json.loads(serialize_json(reply.content))["doc"]


def test_the_first_pull_gets_the_serialisation_made_ahead_and_the_next_a_fresh_one():
    doc, _ = page()
    serialise_ahead(doc)
    assert "to_json" in vars(doc)  # the document's next serialisation is made
    first = pulled(doc)
    assert "to_json" not in vars(doc)  # used once, then Bokeh's own again
    assert first == pulled(doc)  # the same as serialising it at the pull
    assert first["roots"][0]["attributes"]["text"] == "before"


def test_a_change_after_the_serialisation_is_in_the_pull():
    doc, words = page()
    serialise_ahead(doc)
    words.text = "after"
    assert "to_json" not in vars(doc)
    assert pulled(doc)["roots"][0]["attributes"]["text"] == "after"


def test_a_held_document_is_serialised_at_the_pull():
    doc, words = page()
    serialise_ahead(doc)
    doc.hold("collect")
    words.text = "held"  # no change is reported while the document is held
    assert pulled(doc)["roots"][0]["attributes"]["text"] == "held"
