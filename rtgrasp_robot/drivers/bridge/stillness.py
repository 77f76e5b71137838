"""When an arm has come to rest, judged from its measured joint positions over robot time.

The measured velocity cannot decide it: franky-sim's joint 7 chatters at its 1 kHz step once the
hand has closed and opened (``|dq|`` near 0.08 rad/s in every state message, while q stays within
1e-4 rad), so a test on ``dq`` waited out its whole timeout after every trial. The range of q over
a window of robot time sees through a chatter and still catches a drift.
"""

from __future__ import annotations

from collections import deque

import numpy as np
from numpy.typing import NDArray

STILL_WINDOW_S = 0.05
"""How much robot time the reads that show the arm still must span [s]."""
STILL_SPREAD_RAD = 2e-4
"""A joint whose measured q ranges less than this over the window counts as still [rad]: a mean
drift under 4 mrad/s over :data:`STILL_WINDOW_S`."""


class StillnessWindow:
    """The latest measured positions, and whether they show the arm at rest.

    Args:
        window_s: Robot time the reads must span [s].
        spread_rad: The largest range of any joint's q over that span that counts as still [rad].
    """

    def __init__(self, window_s: float = STILL_WINDOW_S, spread_rad: float = STILL_SPREAD_RAD) -> None:
        if window_s <= 0.0 or spread_rad <= 0.0:
            raise ValueError(f"window_s and spread_rad must be positive, got {window_s} and {spread_rad}")
        self.window_s = window_s
        self.spread_rad = spread_rad
        self._reads: deque[tuple[float, NDArray[np.float64]]] = deque()

    def add(self, time_s: float, q_rad: NDArray[np.float64]) -> bool:
        """Add one read (robot time [s], measured q [rad]); whether the arm is now still.

        A read whose robot time is not after the last one starts the window afresh (the robot's
        clock was reset, as a restarted simulator's is).
        """
        reads = self._reads
        if reads and time_s <= reads[-1][0]:
            reads.clear()
        reads.append((time_s, np.asarray(q_rad, dtype=float)))
        while len(reads) > 1 and reads[1][0] <= time_s - self.window_s:
            reads.popleft()
        if time_s - reads[0][0] < self.window_s:
            return False
        q = np.stack([read[1] for read in reads])
        return bool((q.max(axis=0) - q.min(axis=0)).max() < self.spread_rad)
