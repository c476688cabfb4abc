"""The clutter-removal counts the page shows: the round on the scene shown, and the session's
attempts by outcome. State only; the rounds themselves are :func:`vgn.benchmark.run_round`'s and
their metrics :func:`vgn.benchmark.summarize`'s."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

from vgn.benchmark import RoundRecord, round_end

__all__ = ["RoundCounts"]


@dataclass
class RoundCounts:
    """``stats``: the round on the scene shown (``placed``, ``attempts``, ``successes``);
    ``failures_in_row``: its last attempts that failed in a row; ``outcomes``: every attempt
    of the session by reason (the Clutter removal tab's plot)."""

    stats: Counter[str] = field(default_factory=Counter)
    outcomes: Counter[str] = field(default_factory=Counter)
    failures_in_row: int = 0

    def start(self, placed: int) -> None:
        """A new round on a scene of ``placed`` objects."""
        self.stats, self.failures_in_row = Counter(placed=placed), 0

    def record(self, success: bool, reason: str) -> None:
        """One attempt of the round."""
        self.outcomes[reason] += 1
        self.stats["attempts"] += 1
        self.stats["successes"] += int(success)
        self.failures_in_row = 0 if success else self.failures_in_row + 1

    def played(self, rd: RoundRecord) -> None:
        """A whole round played (:func:`vgn.benchmark.run_round`): the scene shown is its last."""
        for a in rd.attempts:
            self.outcomes[a.reason] += 1
        successes = sum(a.success for a in rd.attempts)
        self.stats = Counter(placed=rd.placed, attempts=len(rd.attempts), successes=successes)
        self.failures_in_row = 0
        for a in reversed(rd.attempts):
            if a.success:
                break
            self.failures_in_row += 1

    def copy(self) -> RoundCounts:
        return RoundCounts(Counter(self.stats), Counter(self.outcomes), self.failures_in_row)

    def end(self, num_objects: int, n_grasps: int) -> str | None:
        """Why the round is over (a key of :data:`vgn.benchmark.ROUND_ENDS`) with ``num_objects``
        left and ``n_grasps`` detected, or None while it goes on."""
        end = round_end(num_objects, self.failures_in_row)
        return "no_grasp" if end is None and n_grasps == 0 else end
