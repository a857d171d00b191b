"""Tools for testing claims about the exact tabular half: a brute-force oracle and hypothesis strategies.

:func:`brute_force_verdict` enumerates every concrete reachable state of a tiny grid (pegs and disks
as cell sets, the rules written out again here in plain Python), computes Q* by its own backward
induction, applies a user's ``phi`` to *every* decision state (not once per record), groups the
states and decides Q*-, a*- and pi*-irrelevance and the distances of :func:`hsa_theory.verify_abstraction`.
It shares nothing with :mod:`hsa_theory.decisions` or :mod:`hsa_theory.solve` (only the public
views and the grid's Morton conventions), so agreement between the two is evidence for both.

It is exponential in ``n``: grids past :data:`BRUTE_LIMIT` ground-state moves are refused with one line.

>>> from hsa_theory import Grid
>>> full = lambda v: (v.holding, v.t, v.level, tuple(o.bits for o in v.octants))
>>> b = brute_force_verdict(Grid(2, 2), full)
>>> b["q_star_irrelevant"], b["decision_states"], b["observation_classes"]
(True, 2912, 2912)
>>> brute_force_verdict(Grid(2, 2), lambda v: (v.holding, v.t))["epsilon_q"]
1

The hypothesis strategies (:func:`grids`, :func:`ground_states`, :func:`augmented_states`,
:func:`octant_permutations`, :func:`coarsenings`) draw what property tests of the theory need; they import
hypothesis (the ``test`` extra) when first called.  ``docs/testing.md`` is a tutorial, with the pytest
plugin's fixtures (:mod:`hsa_theory.pytest_plugin`).

>>> from hypothesis import find
>>> s = find(augmented_states(Grid(4, 1)), lambda s: s.level == 2 and s.holding)
>>> s.chain, s.prefix, s.pegs
((0,), 0, (-1,))
"""
from __future__ import annotations

import itertools
import math
from collections import defaultdict
from typing import Callable, NamedTuple

from .grid import HAND, Grid
from .solve import reachable_orbits
from .views import CONTENTS, Abstraction, DecisionView, GroundView, StateView

BRUTE_LIMIT = 5e6
"""Most ``disk sets x peg configurations x stages x cells`` moves the oracle will make."""
_HAND = -1


def _move(pegs: tuple, disks: frozenset, cell: int) -> tuple[tuple, int]:
    """The paper's move-effect on cell sets: grasp a peg from ``cell`` with an empty hand (reward -1 when
    it stood on a disk), or place the held peg on a peg-free ``cell`` (reward +1 on a disk)."""
    holding = _HAND in pegs
    if not holding:
        if cell in pegs:
            return tuple(sorted(_HAND if p == cell else p for p in pegs)), (-1 if cell in disks else 0)
        return pegs, 0
    if cell in pegs:
        return pegs, 0
    return tuple(sorted(cell if p == _HAND else p for p in pegs)), (1 if cell in disks else 0)


def brute_force_size(grid: Grid) -> int:
    """The moves :func:`brute_force_verdict` would make (an upper bound)."""
    N, n = grid.n_cells, grid.n
    return math.comb(N, n) * (math.comb(N, n) + math.comb(N, n - 1)) * grid.tmax * N


def ground_values(grid: Grid, disks: frozenset) -> list[dict]:
    """``V[t][pegs]`` over the states reachable at each ``t`` (from every start with these disks), by
    forward reachability and then backward induction, discounted by the grid's ``gamma`` per stage
    (exact ``Fraction`` values when ``gamma < 1``); ``V[tmax]`` is 0."""
    N, n, T = grid.n_cells, grid.n, grid.tmax
    free = [c for c in range(N) if c not in disks]
    reach = [set(itertools.combinations(free, n))]
    for _ in range(T - 1):
        reach.append({_move(p, disks, c)[0] for p in reach[-1] for c in range(N)})
    g = _gamma(grid)
    V = [dict() for _ in range(T + 1)]
    V[T] = defaultdict(int)
    for t in range(T - 1, -1, -1):
        for p in reach[t]:
            V[t][p] = max(r + g * V[t + 1][q] for q, r in (_move(p, disks, c) for c in range(N)))
    return V


def _gamma(grid: Grid):
    """The discount as this module computes with it: the int 1, or the grid's exact ``Fraction``
    (so that every value is an exact rational and the verdicts compare them exactly)."""
    return 1 if grid.gamma == 1 else grid.gamma


def _contents(cells, pegs: tuple, disks: frozenset):
    kinds = 0
    for c in cells:
        peg, disk = c in pegs, c in disks
        kinds |= 4 if peg and disk else 1 if peg else 2 if disk else 8
    return CONTENTS[kinds]


def decisions(grid: Grid, ground: bool = False, state: bool = False):
    """Every reachable decision as ``(view, [(action, Q*)...])``, one per concrete state: per ground
    state and stage, every level and focus of the augmented MDP (actions: octants 0..7), or with
    ``ground`` the ground MDP itself (actions: cells, viewed by their :class:`~hsa_theory.views.Contents`).
    With ``state`` the augmented decisions' views are their :class:`~hsa_theory.views.StateView`."""
    N, n, L, T = grid.n_cells, grid.n, grid.L, grid.tmax
    if brute_force_size(grid) > BRUTE_LIMIT:
        raise ValueError(f"brute force at m={grid.m}, n={n}, tmax={T} would make about {brute_force_size(grid):.2g} "
                         f"moves, over {BRUTE_LIMIT:.0g}; use a smaller grid")
    g = _gamma(grid)
    for D in itertools.combinations(range(N), n):
        disks = frozenset(D)
        V = ground_values(grid, disks)
        for t in range(T):
            for pegs in V[t]:
                q = [r + g * V[t + 1][p] for p, r in (_move(pegs, disks, c) for c in range(N))]
                holding = _HAND in pegs
                if ground:
                    view = GroundView(t, holding, _contents(range(N), pegs, disks))
                    yield view, [(_contents((c,), pegs, disks), q[c]) for c in range(N)]
                    continue
                for level in range(1, L + 1):
                    per = 8 ** (L - level)
                    for prefix in range(8 ** (level - 1)):
                        blocks = [range((8 * prefix + a) * per, (8 * prefix + a + 1) * per) for a in range(8)]
                        if state:
                            focus = tuple(prefix // 8 ** k % 8 for k in reversed(range(level - 1)))
                            view = StateView(grid.m, level, t, holding, tuple(p for p in pegs if p != _HAND), D, focus)
                        else:
                            view = DecisionView(level, t, holding, tuple(_contents(b, pegs, disks) for b in blocks))
                        yield view, [(a, max(q[c] for c in b)) for a, b in enumerate(blocks)]


def brute_force_verdict(grid: Grid, phi: Callable | Abstraction, states: list | None = None) -> dict:
    """Q*-, a*- and pi*-irrelevance (class readings; pairwise for a* and pi*), the observation classes,
    ``epsilon_q``, ``epsilon_v``, ``epsilon_pi`` and the share of decision states in violating classes,
    from every concrete decision state (see the module docstring); at ``gamma < 1`` (the grid's) the values
    and distances are exact ``Fraction`` s.  ``states`` may pass ``list(decisions(grid, ground, state))`` to check
    several abstractions from one enumeration; a concrete-state abstraction (``state=True``) reads each state's
    :class:`~hsa_theory.views.StateView`."""
    abst = phi if isinstance(phi, Abstraction) else Abstraction(phi)
    key_of = abst.action_key or (lambda view, a: a)  # a state abstraction tells every action apart
    by_key = defaultdict(list)     # (phi, action key) -> Q* of every action carrying it, in every state
    classes = defaultdict(list)    # (phi, keys on offer) -> per state (V*, {key: worst Q*}, optimal keys)
    count = 0
    for view, actions in (decisions(grid, abst.ground, abst.state) if states is None else states):
        obs = abst.phi(view)
        worst, best = {}, {}
        for a, q in actions:
            e = key_of(view, a)
            by_key[obs, e].append(q)
            worst[e] = min(worst.get(e, q), q)
            best[e] = max(best.get(e, q), q)
        v = max(best.values())
        optimal = frozenset(e for e, q in worst.items() if q == v)  # every action with the key is optimal
        classes[obs, frozenset(worst)].append((v, worst, optimal))
        count += 1
    bad_obs = {o for (o, _), qs in by_key.items() if max(qs) != min(qs)}
    eps_q = max(max(qs) - min(qs) for qs in by_key.values())
    eps_v = eps_pi = 0
    in_q = in_a = in_pi = 0
    pi_pair = True
    for (obs, offer), states in classes.items():
        vs = [v for v, _, _ in states]
        eps_v = max(eps_v, max(vs) - min(vs))
        pi = min(max(v - worst[e] for v, worst, _ in states) for e in offer)
        eps_pi = max(eps_pi, pi)
        sets = [opt for _, _, opt in states]   # two states share an optimal key (an empty set shares none)
        pi_pair &= all(a & b for a, b in itertools.combinations(set(sets), 2)) and sets.count(frozenset()) < 2
        in_pi += len(states) * (pi > 0)
        in_a += len(states) * (pi > 0 or max(vs) != min(vs))
        in_q += len(states) * (obs in bad_obs and any(e in offer and (obs, e) in by_key
                                                       and max(by_key[obs, e]) != min(by_key[obs, e])
                                                       for e in offer))
    return {"q_star_irrelevant": eps_q == 0,
            "a_star_irrelevant": {"pairwise": eps_v == 0 and pi_pair, "class": eps_v == 0 and eps_pi == 0},
            "pi_star_irrelevant": {"pairwise": pi_pair, "class": eps_pi == 0},
            "observation_classes": len(classes), "decision_states": count,
            "epsilon_q": eps_q, "epsilon_v": eps_v, "epsilon_pi": eps_pi,
            "violating_share": {"q_star": in_q / count, "a_star": in_a / count, "pi_star": in_pi / count}}


# ----------------------------------------------------------------------------- hypothesis strategies
def _strategies():
    """``hypothesis.strategies``, or one line saying how to install it."""
    try:
        from hypothesis import strategies
    except ImportError:
        raise ImportError("hsa_theory.testing's strategies need hypothesis: pip install 'hsa-toolkit[test]'") from None
    return strategies


class GroundState(NamedTuple):
    """A reachable ground state: ``pegs`` (sorted cells, :data:`~hsa_theory.grid.HAND` first when one is
    held), ``disks`` (sorted cells) and the overt stage ``t`` (``0..tmax-1``)."""

    pegs: tuple
    disks: tuple
    t: int

    @property
    def holding(self) -> bool:
        return HAND in self.pegs


class AugmentedState(NamedTuple):
    """A reachable augmented state: a :class:`GroundState`'s fields, the ``level`` (1..L), the focus
    ``prefix`` and the ``chain`` of octants chosen from level 1 to reach it (``prefix`` in base 8)."""

    pegs: tuple
    disks: tuple
    t: int
    level: int
    prefix: int
    chain: tuple

    @property
    def holding(self) -> bool:
        return HAND in self.pegs


def grids(max_cells: int = 64, max_n: int = 2, tmax: tuple[int, int] | None = None):
    """Grids with at most ``max_cells`` cells and ``n <= max_n``; ``tmax``: None for the paper's ``2 n``,
    or an inclusive range ``(lo, hi)`` of horizons."""
    st = _strategies()
    sides = [m for m in (2, 4, 8, 16, 32, 64) if m**3 <= max_cells]
    if not sides or max_n < 1:
        raise ValueError(f"no grid has at most {max_cells} cells and 1 <= n <= {max_n}")
    lo_hi = st.none() if tmax is None else st.integers(*tmax)
    return st.builds(Grid, st.sampled_from(sides), st.integers(1, max_n), lo_hi).filter(
        lambda g: 2 * g.n <= g.n_cells)


def ground_states(grid: Grid):
    """Reachable ground states of ``grid``: an orbit ``(hand, pegs placed, t)`` that some policy reaches
    (:func:`hsa_theory.solve.reachable_orbits`; reachability is a union of orbits), then its cells."""
    st = _strategies()
    reach = reachable_orbits(grid)
    orbits = [(h, j, t) for h in (0, 1) for j in range(grid.n + 1 - h) for t in range(grid.tmax) if reach[h, j, t]]

    @st.composite
    def draw(draw_):
        h, j, t = draw_(st.sampled_from(orbits))
        cells = draw_(st.lists(st.integers(0, grid.n_cells - 1), min_size=2 * grid.n - h - j,
                               max_size=2 * grid.n - h - j, unique=True))
        disks = cells[:grid.n]
        pegs = disks[:j] + cells[grid.n:] + [HAND] * h
        return GroundState(tuple(sorted(pegs)), tuple(sorted(disks)), t)
    return draw()


def augmented_states(grid: Grid):
    """Reachable augmented states: a :func:`ground_states` draw and a focus chain of ``level - 1`` octants."""
    st = _strategies()

    @st.composite
    def draw(draw_):
        g = draw_(ground_states(grid))
        level = draw_(st.integers(1, grid.L))
        chain = tuple(draw_(st.lists(st.integers(0, 7), min_size=level - 1, max_size=level - 1)))
        prefix = 0
        for a in chain:
            prefix = 8 * prefix + a
        return AugmentedState(g.pegs, g.disks, g.t, level, prefix, chain)
    return draw()


def octant_permutations(grid: Grid, level: int, prefix: int):
    """Cell permutations (``perm[c]``: where cell ``c`` goes) that map each octant of the focus
    ``(level, prefix)`` onto itself, and the rest of the grid onto itself: the symmetry under which a
    decision's view and Q* stay the same (apply one with :func:`permute`)."""
    import numpy as np
    st = _strategies()
    per = grid.cells_per_octant(level)
    start = prefix * 8 * per
    blocks = [list(range(start + a * per, start + (a + 1) * per)) for a in range(8)]
    blocks.append([c for c in range(grid.n_cells) if not start <= c < start + 8 * per])

    @st.composite
    def draw(draw_):
        perm = np.arange(grid.n_cells)
        for b in blocks:
            if len(b) > 1:
                perm[b] = draw_(st.permutations(b))
        return perm
    return draw()


def permute(state, perm):
    """``state`` (a :class:`GroundState` or :class:`AugmentedState`) with its pegs and disks moved by ``perm``
    (the focus and ``t`` stay)."""
    pegs = tuple(sorted(HAND if p == HAND else int(perm[p]) for p in state.pegs))
    return state._replace(pegs=pegs, disks=tuple(sorted(int(perm[d]) for d in state.disks)))


def coarsenings():
    """Random coarsenings of the ``full`` sensor's view, as functions of a
    :class:`~hsa_theory.views.DecisionView`: drop any of hand, stage and level, mask each octant's four
    bits, OR octants together, and perhaps fold the rest into a few buckets (a salted CRC, deterministic)."""
    import zlib
    st = _strategies()

    @st.composite
    def draw(draw_):
        likely = st.sampled_from([True, True, True, False])
        keep = draw_(st.tuples(likely, likely, likely))
        masks = draw_(st.just([15] * 8) | st.lists(st.sampled_from([15, 15, 15, 7, 11, 13, 14, 3, 0]),
                                                   min_size=8, max_size=8))
        groups = draw_(st.sampled_from([list(range(8)), list(range(8)), [0, 1, 2, 3, 0, 1, 2, 3]])
                       | st.lists(st.integers(0, 7), min_size=8, max_size=8))
        buckets = draw_(st.sampled_from([None, None, None, 2, 50, 10**9]))

        def phi(v):
            octs = [0] * 8
            for a, o in enumerate(v.octants):
                octs[groups[a]] |= o.bits & masks[a]
            key = (v.holding if keep[0] else None, v.t if keep[1] else None, v.level if keep[2] else None,
                   tuple(octs))
            return key if buckets is None else zlib.crc32(repr(key).encode()) % buckets
        phi.__name__ = f"coarsening(keep={keep}, masks={masks}, groups={groups}, buckets={buckets})"
        return phi
    return draw()
