"""One round of a batched branch and bound: which boxes to split, popped from its heap.

The geometric, the physical indices' and the data sheet's branch and bounds (branch_and_bound.py,
physics_bound.py, datasheet_bound.py) split up to BATCH boxes a round and bound their children in
one call of the numpy interval model, which needs the boxes of one call to share their active axes
(active_groups); the last two pop their rounds with pop_round.
"""

from __future__ import annotations

import heapq

import numpy as np

#: Boxes split per round of a branch and bound (their children evaluated in one call). Larger
#: rounds share numpy's per-call cost but split boxes that a value found in the round would
#: have discarded; on the certification benchmark's demo optimum (CPU s / boxes: config box to
#: 0.1 %, six axes to 1 %, six axes to 0.1 %): 32: 1.27 / 2747, 2.73 / 4979, 5.0 / 9039;
#: 64: 1.53 / 3879, 2.54 / 4979, 5.09 / 10279; 128: 2.07 / 5543, 2.54 / 4979, 5.8 / 11847. 64
#: keeps the six-axis box to 1 % within its 3 s with a margin, at 0.26 s more at 0.1 %.
BATCH = 64


def active_groups(pairs) -> list[tuple[list[int], np.ndarray, np.ndarray]]:
    """The boxes `pairs` [(low (6,), high (6,)), ...] grouped by their active axes (high > low): per
    group its indices into `pairs` and the boxes' lows and highs (n, 6), in the order first met."""
    groups: dict[bytes, list[int]] = {}
    for index, (low, high) in enumerate(pairs):
        groups.setdefault((np.asarray(high) > np.asarray(low)).tobytes(), []).append(index)
    out = []
    for indices in groups.values():
        lows, highs = (np.array([pairs[i][end] for i in indices], dtype=float) for end in (0, 1))
        out.append((indices, lows, highs))
    return out


def pop_round(heap: list, counter, excess, gap: float, kept: list, room) -> tuple[list, bool]:
    """Up to BATCH boxes (objects with low and high (6,)) to split, popped from `heap` (entries
    (-excess, count, box)): a box within `gap` goes to `kept`, one whose priority went stale goes
    back with its new one, a point box (nothing to split, bounded as tightly as it gets) to `kept`;
    room(n) says whether n boxes may be split this round (the budget). Returns (the boxes to split,
    whether the budget ended the round); every popped box is split, kept or pushed back."""
    batch: list = []
    while heap and len(batch) < BATCH:
        _, _, box = heapq.heappop(heap)
        current = excess(box)
        if current <= gap:
            kept.append(box)
            continue
        if heap and -heap[0][0] > current:
            heapq.heappush(heap, (-current, next(counter), box))  # stale: better values were found since
            continue
        if not np.any(box.high > box.low):
            kept.append(box)
            continue
        if not room(len(batch) + 1):
            heapq.heappush(heap, (-current, next(counter), box))
            return batch, True
        batch.append(box)
    return batch, False
