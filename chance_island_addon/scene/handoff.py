"""A part's result computed elsewhere (the command line's worker), handed to its next build.

The sea and the scatter each hold one :class:`Handoff`: the command line offers what its
worker process computes for this very heightmap and these settings, and the builder takes
it when its step comes, or computes the result itself when none was offered for them.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from typing import Any

__all__ = ["Handoff"]


class Handoff:
    """One result offered for the next build of one part, taken at most once."""

    def __init__(self) -> None:
        self._offer: tuple[Any, Hashable, Any] | None = None

    def offer(self, maps: Any, key: Hashable, result: Any | Callable[[], Any]) -> None:
        """Offer ``result`` for a build of this very ``maps`` object with settings ``key``.

        Parameters
        ----------
        maps:
            The terrain it was computed from (compared by identity).
        key:
            The settings it was computed with (compared by equality).
        result:
            The result, or a function returning it once it is there (called when it is
            taken; None from it: the builder computes its own).
        """
        self._offer = (maps, key, result)

    def take(self, maps: Any, key: Hashable) -> Any | None:
        """The result offered for ``maps`` and ``key`` (then no longer offered), or None."""
        if self._offer is None or self._offer[0] is not maps or self._offer[1] != key:
            return None
        result = self._offer[2]
        self._offer = None
        return result() if callable(result) else result
