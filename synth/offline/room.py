"""The optional room of offline renders (``render --room small|hall``, ``--room-level-db``): the
instrument's room (:mod:`singingbowl.synth.room`, the code the plugin's Room parameters run), streamed
block by block: a render in blocks equals one in one piece."""

from __future__ import annotations

import numpy as np

from ..room import ROOM_KINDS, ROOMS, new_room, room_block, room_set

__all__ = ["ROOMS", "Room"]


class Room:
    """A room of the kind ``name`` (:data:`ROOMS`) at ``sample_rate`` (Hz) for ``channels`` (1 or 2)
    channels, at ``level_db`` (dB re the room's own level)."""

    def __init__(self, name: str, sample_rate: float, channels: int, level_db: float = 0.0):
        if name not in ROOMS:
            raise ValueError(f"room: must be none or one of {', '.join(ROOMS)}, got {name!r}")
        if not -120.0 <= float(level_db) <= 40.0:
            raise ValueError(f"room level: must be -120 to 40 dB, got {level_db!r}")
        self.channels = int(channels)
        self.lines, self.history, self.state = new_room(float(sample_rate))
        room_set(self.lines, self.history, self.state, ROOM_KINDS.index(name), float(level_db), float(sample_rate))

    def process(self, block: np.ndarray) -> np.ndarray:
        """``block`` (channels x samples) with the room added, in place; returned."""
        x = np.ascontiguousarray(block, dtype=np.float64)
        room_block(x, self.channels, self.lines, self.history, self.state)
        block[...] = x
        return block
