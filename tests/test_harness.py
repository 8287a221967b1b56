"""The shared harness's own promises, where a benchmark relies on them."""

from __future__ import annotations

import pytest

from tests.harness import logs_folder


def test_a_logs_folder_goes_after_a_run_and_stays_after_a_failure(capsys):
    with logs_folder("granpack-test-") as folder:
        (folder / "server.log").write_text("served")
    assert not folder.exists()
    assert capsys.readouterr().err == ""
    with pytest.raises(RuntimeError), logs_folder("granpack-test-") as kept:
        (kept / "server.log").write_text("stopped")
        raise RuntimeError("the server stopped")
    try:
        assert (kept / "server.log").read_text() == "stopped"
        assert str(kept) in capsys.readouterr().err  # said where to read them
    finally:
        (kept / "server.log").unlink()
        kept.rmdir()
