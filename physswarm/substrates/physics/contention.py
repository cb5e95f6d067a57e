"""Who may start a move this round: the local contention of the spec's "Concurrent moves".

A module may start a move only when no module within two faces of it is moving or starting one.
Modules settle it as robots without IDs would: each draws a number, and a module decides when
its draw is the lowest among the modules within two faces that could still start; a module that
decides to move blocks those around it until its move ends, one that decides to stay is done.
Run as parallel passes, that protocol takes about twenty passes at N = 1000. A decision reads
only the deciding module's view, fixed for the round, so the outcome is that of one scan in draw
order, which is what `take_turns` does (tests compare it with the passes).
"""

from __future__ import annotations

import numpy as np

from physswarm.core.jit import njit


@njit(cache=True)
def neighbour_lists(pairs, n):
    """Adjacency of the undirected `pairs` among n modules: module m's neighbours are
    ``others[starts[m]:starts[m + 1]]``, in the order of `pairs`."""
    starts = np.zeros(n + 1, dtype=np.int64)
    for k in range(pairs.shape[0]):
        starts[pairs[k, 0] + 1] += 1
        starts[pairs[k, 1] + 1] += 1
    for m in range(n):
        starts[m + 1] += starts[m]
    fill = starts[:-1].copy()
    others = np.empty(2 * pairs.shape[0], dtype=np.int64)
    for k in range(pairs.shape[0]):
        a, b = pairs[k, 0], pairs[k, 1]
        others[fill[a]] = b
        fill[a] += 1
        others[fill[b]] = a
        fill[b] += 1
    return starts, others


@njit(cache=True)
def take_turns(order, starts, others, eligible, moves):
    """The modules that decide this round (sorted), given the modules `eligible` to start,
    the turn `order` (ascending draw), the neighbourhoods (`neighbour_lists`) and whether
    each module's decision is to move (`moves`)."""
    eligible = eligible.copy()
    decided = np.zeros(eligible.size, dtype=np.bool_)
    for m in order:
        if not eligible[m]:
            continue
        eligible[m] = False
        decided[m] = True
        if moves[m]:
            for k in range(starts[m], starts[m + 1]):
                eligible[others[k]] = False
    return np.flatnonzero(decided)
