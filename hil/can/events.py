"""Safety-relevant events on a CAN link, recorded by the drivers for the run report."""

from __future__ import annotations

from typing import NamedTuple

__all__ = ["CanEvent"]


class CanEvent(NamedTuple):
    """One event: ``t`` [s] on the driver's clock, ``kind`` (e.g. ``"node_lost"``, ``"drive_fault"``,
    ``"hold"``, ``"recovered"``, ``"bus_off"``, ``"retry"``, ``"timeout"``), the node id and joint it
    concerns (None for the whole link) and a human-readable ``detail``."""

    t: float
    kind: str
    node_id: int | None
    joint: str | None
    detail: str
