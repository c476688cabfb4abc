"""How the project's messages say counts."""

from __future__ import annotations

__all__ = ["plural"]


def plural(n: int, noun: str, many: str | None = None) -> str:
    """``n`` and ``noun`` in the number ``n`` asks for: "1 grasp", "2 grasps", "0 grasps";
    ``many`` is the plural where it is not ``noun + "s"``."""
    return f"{n} {noun if n == 1 else (many or noun + 's')}"
