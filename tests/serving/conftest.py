"""Fixtures of the serving tests: one ``panel serve`` of the explorer per module.

The browser is the session's one Chromium (``tests/conftest.py``).
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from served import Server, start_server, stop_server


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    srv = start_server(tmp_path_factory.mktemp("serve") / "server.log")
    yield srv
    stop_server(srv)
