"""The attempts the Failures tab browses: this session's own, or a benchmark run's read from its
directory, and a comparison of that run with another of the same scenes.

Holds state only; reading and comparing runs is the library's (:mod:`vgn.attempts`).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from app.errors import AppError
from vgn.attempts import Attempt, AttemptError, RoundSideBySide, compare_runs, read_run

__all__ = ["RunBrowser", "BrowsedComparison", "DifferingAttempt", "MAX_ATTEMPTS"]

#: attempts kept in memory (oldest dropped), so a long session does not grow without bound
MAX_ATTEMPTS = 300

OutcomeFilter = Literal["all", "success", "failure", "differs"]
TouchedFilter = Literal["all", "table", "object", "nothing"]


@dataclass(frozen=True)
class DifferingAttempt:
    """An attempt whose outcome differs between the browsed run and the other: its round and
    attempt number, its index into :attr:`RunBrowser.attempts`, and the two reasons."""

    round: int | None
    attempt: int
    index: int
    reason: str
    other_reason: str


@dataclass(frozen=True)
class BrowsedComparison:
    """The browsed run beside ``other``: the other's summary, how many attempts were compared
    (both started from the same scene), those that differ, and every round side by side."""

    other: Path
    summary: dict[str, Any]
    compared: int
    differ: list[DifferingAttempt]
    rounds: list[RoundSideBySide] = field(default_factory=list)


class RunBrowser:
    """This session's attempts (the last :data:`MAX_ATTEMPTS`), or a loaded run's."""

    def __init__(self) -> None:
        self.attempts: deque[Attempt] = deque(maxlen=MAX_ATTEMPTS)
        #: the benchmark run browsed (None: this session's attempts) and its summary
        self.run_dir: Path | None = None
        self.summary: dict[str, Any] | None = None
        self.comparison: BrowsedComparison | None = None

    def add(self, attempt: Attempt) -> None:
        """A new attempt of this session's (browsing a loaded run ends: the list is the
        session's again)."""
        if self.run_dir is not None:
            self.attempts, self.run_dir, self.summary, self.comparison = (
                deque(maxlen=MAX_ATTEMPTS),
                None,
                None,
                None,
            )
        self.attempts.append(attempt)

    def drop_last(self, attempt: Attempt) -> None:
        """Take back ``attempt`` if it is the last one (an undone execution)."""
        if self.attempts and self.attempts[-1] is attempt:
            self.attempts.pop()

    def load(self, run_dir: Path) -> int:
        """Browse the attempts of a benchmark run directory; returns how many it has."""
        try:
            recs, summary = read_run(run_dir)
        except AttemptError as exc:
            raise AppError(str(exc)) from None
        self.attempts = deque(recs[-MAX_ATTEMPTS:], maxlen=MAX_ATTEMPTS)
        self.run_dir, self.summary, self.comparison = run_dir, summary, None
        return len(recs)

    def compare_with(self, other: Path) -> BrowsedComparison:
        """Set the browsed run beside ``other``, a run of the same scenes
        (:func:`vgn.attempts.compare_runs`); the differing attempts index :attr:`attempts`."""
        if self.run_dir is None:
            raise AppError("open a benchmark run first (Scene tab: Open path), then compare it with another")
        try:
            c = compare_runs(self.run_dir, other)
        except AttemptError as exc:
            raise AppError(str(exc)) from None
        offset = len(c.attempts_a) - len(self.attempts)  # the deque keeps the last MAX_ATTEMPTS
        differ = [
            DifferingAttempt(r, k, i - offset, c.attempts_a[i].reason, c.attempts_b[j].reason)
            for r, k, i, j in c.differ
            if i >= offset
        ]
        self.comparison = BrowsedComparison(other, c.b, c.compared, differ, c.rounds)
        return self.comparison

    def filter(
        self, *, outcome: OutcomeFilter = "all", reason: str = "all", touched: TouchedFilter = "all"
    ) -> list[int]:
        """Indices of the attempts with ``outcome`` ("differs": those whose outcome differs in
        the run compared with), ``reason``, and what the hand ``touched`` before the fingers
        closed (attempts without recorded contacts match only "all")."""
        differs = {d.index for d in self.comparison.differ} if self.comparison is not None else set()
        out = []
        for i, a in enumerate(self.attempts):
            if outcome == "differs" and i not in differs:
                continue
            if (outcome == "success" and not a.success) or (outcome == "failure" and a.success):
                continue
            if reason != "all" and a.reason != reason:
                continue
            if touched != "all":
                if a.contacts is None:
                    continue
                bodies = {c["body"] for c in a.contacts if c["phase"] in ("pregrasp", "approach")}
                if touched == "table" and "table" not in bodies:
                    continue
                if touched == "object" and not (bodies - {"table"}):
                    continue
                if touched == "nothing" and bodies:
                    continue
            out.append(i)
        return out
