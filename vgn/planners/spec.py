"""One registered planner (:class:`PlannerSpec`): how it is named, described and made. The
built-in specs (:mod:`vgn.planners.builtin`) and the registry (:mod:`vgn.planners.registry`)
stand on it."""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from vgn.errors import ConfigError

if TYPE_CHECKING:
    from vgn.params import DetectionParams
    from vgn.planners.base import GraspPlanner

__all__ = ["PlannerSpec"]


@dataclass(frozen=True)
class PlannerSpec:
    """One registered planner.

    Attributes:
        name: its name (``--planner NAME``): lower case letters, digits, ``-`` and ``_``.
        description: one line for the help and the app.
        factory: ``factory(checkpoint, **options) -> GraspPlanner``; ``checkpoint`` is a path
            or None (then the default, or none for a planner without one).
        needs_checkpoint: whether it runs a network from a checkpoint file.
        default_checkpoint: the file it uses when none is given (None: it must be given, or
            it needs none).
        original_params: its authors' post-processing (None: it has no other than the
            defaults).
        source: where it came from: ``built-in`` or the entry point's ``module:object``.
    """

    name: str
    description: str
    factory: Callable[..., GraspPlanner]
    needs_checkpoint: bool = False
    default_checkpoint: Callable[[], Path | None] | None = None
    original_params: DetectionParams | None = None
    source: str = "built-in"

    def __post_init__(self) -> None:
        if not re.fullmatch(r"[a-z0-9][a-z0-9_-]*", self.name or ""):
            raise ConfigError(
                f"a planner's name must be lower case letters, digits, - or _: got {self.name!r}"
            )

    def checkpoint_for(self, checkpoint: str | Path | None = None) -> Path | None:
        """The file it runs on: ``checkpoint``, else its default (None: it takes none); a
        :class:`ConfigError` where it needs one and has none, or takes none and is given one."""
        if checkpoint is None and self.default_checkpoint is not None:
            checkpoint = self.default_checkpoint()
        if self.needs_checkpoint and checkpoint is None:
            raise ConfigError(f"planner {self.name!r} needs a checkpoint: give --checkpoint FILE")
        if not self.needs_checkpoint and checkpoint is not None:
            raise ConfigError(
                f"planner {self.name!r} takes no checkpoint: leave out --checkpoint ({checkpoint})"
            )
        return None if checkpoint is None else Path(checkpoint)

    def make(self, checkpoint: str | Path | None = None, **options: Any) -> GraspPlanner:
        """The planner, on ``checkpoint`` (or its default: :meth:`checkpoint_for`)."""
        return self.factory(self.checkpoint_for(checkpoint), **options)
