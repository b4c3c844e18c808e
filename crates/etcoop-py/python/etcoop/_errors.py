"""Exceptions raised by etcoop (plain classes, so that they pickle across Dask/Ray workers)."""
from __future__ import annotations

from typing import Optional


class ScenarioError(ValueError):
    """A scenario that does not load or validate.

    The message is the one ``etcoop run`` prints. Attributes:

    * ``field``: the dotted path of the bad field (``"trigger.xi"``,
      ``"arms[0].links[1].mass"``), or the key of a bad override; ``None`` when the error is
      not about one field (file not found, TOML syntax);
    * ``kind``: ``"field"``, ``"override"``, ``"parse"`` or ``"not_found"``;
    * ``origin``: the file or built-in (``"built-in `paper`"``);
    * ``line``: the line of a TOML syntax error;
    * ``detail``: the message without the origin and field;
    * ``point``: for a sweep, the grid point (``"trigger.xi=0.5, seed=..."``).
    """

    def __init__(
        self,
        message: str,
        kind: Optional[str] = None,
        field: Optional[str] = None,
        origin: Optional[str] = None,
        line: Optional[int] = None,
        detail: Optional[str] = None,
        point: Optional[str] = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.kind = kind
        self.field = field
        self.origin = origin
        self.line = line
        self.detail = detail
        self.point = point

    def __reduce__(self):
        return (
            type(self),
            (self.message, self.kind, self.field, self.origin, self.line, self.detail, self.point),
        )


class SimulationError(RuntimeError):
    """A run that cannot start (e.g. a trigger that needs signals the controller lacks)."""
