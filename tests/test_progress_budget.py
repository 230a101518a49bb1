"""A progress bar with a time budget moves with the time spent (issue 22 item 6: `selective
plan` used to sit at 0 % while its solver used its whole time limit)."""

from __future__ import annotations

import io
import sys
import time

import pytest

from aheadcover.cli.common import Progress


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_budgeted_bar_moves_without_calls_and_stops_when_done(monkeypatch: pytest.MonkeyPatch
                                                                ) -> None:
    err = _Tty()
    monkeypatch.setattr(sys, "stderr", err)
    p = Progress("planning", True, budget_s=1.0)
    p.stage("solve")  # a pipeline reports only its stages
    time.sleep(1.3)
    assert p._last >= 90  # the share of the budget used
    p.done()
    assert p._ticker is None
    shown = p._last
    time.sleep(0.7)
    assert p._last == shown  # nothing moves after done()
    assert "planning: solve" in err.getvalue()


def test_without_a_budget_or_a_terminal_nothing_ticks(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sys, "stderr", io.StringIO())  # not a terminal
    p = Progress("planning", True, budget_s=0.2)
    assert p._ticker is None and not p.enabled
    q = Progress("planning", True)
    assert q._ticker is None
