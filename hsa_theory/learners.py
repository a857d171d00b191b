"""Tabular Sarsa, Q-learning and every-visit Monte Carlo on tabular pegs on disks, in numba.

Four **variants** differ only in what the table is indexed by (:class:`TabularConfig`):

=============  ==========================================  ===============================  ==========
variant        state                                       action -> table entry            actions
=============  ==========================================  ===============================  ==========
``standard``   ``(t, h, l, sensor masks)``                 the octant                       8
``lookahead``  ``(t, h, l)``                               the octant's 2 reduced bits      8
``deictic``    ``(t, h)``, one level                       the cell's ``cell_code``         ``m^3``
``ground``     ``(sorted pegs, sorted disks, t)``          the cell                         ``m^3``
=============  ==========================================  ===============================  ==========

The authors' protocol is the default (``docs/tabular.md``, Learner and Protocol): step size
0.02, no discount, greedy with ties broken uniformly at random (``epsilon`` = 0), and a never-seen
entry starts at the optimistic ``ceil((tmax - t) / 2)``, the places still possible with ``t``
counted from 0.  Between levels the reward is 0 and a level bootstraps from the next level; the
last level bootstraps from level 1 of the next overt stage; after the last stage the value is 0.
With ``epsilon = 0`` Sarsa and Q-learning make identical updates (the next action is a greedy one).
Monte Carlo updates every visit, last decision first, towards the undiscounted return from it.

The world is the theory core's: :func:`~hsa_theory.world.sample_initial`,
:func:`~hsa_theory.world.hsa_step`, :func:`~hsa_theory.world.move_effect` and the sensor kernels
are called from the loop, never re-implemented.  All randomness (initial scenes, tie-breaking,
exploration) is one ``numpy.random.Generator`` seeded once, so a seed fixes every bit.

Two table sizes are counted after each episode: ``entries_updated`` (entries that received at
least one update) and ``entries_inserted``, the authors' semantics, where looking up an unseen
entry during greedy selection inserts it (8 per new standard state, the codes present for
lookahead and deictic, ``m^3`` per new ground state).

>>> lr = TabularLearner(TabularConfig(m=4, n=1, episodes=20_000), seed=0)
>>> log = lr.run()
>>> float(log.placed[:1000].mean()), float(log.placed[-1000:].mean())   # placed per episode
(0.0, 1.0)
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Callable, NamedTuple

import numpy as np
from numba import njit

from .grid import HAND, Grid
from .sensors import SENSORS, cell_code, channels, full_masks, octant_code
from .hash_index import find, find_or_insert, grow_rows, grown, has_room, new_index
from .world import held_peg, hsa_step, move_effect, placed_count, sample_initial

VARIANTS = ("standard", "lookahead", "deictic", "ground")
"""What the table is indexed by (module docstring)."""
LEARNERS = ("sarsa", "qlearning", "mc")
"""Update rules: Sarsa, Q-learning, every-visit constant-step Monte Carlo."""
STANDARD, LOOKAHEAD, DEICTIC, GROUND = range(4)
SARSA, QLEARNING, MC = range(3)
INSERTED, UPDATED = 1, 2
"""Entry flags: looked up by greedy selection, updated at least once."""

# Layout of the integer parameter vector handed to the kernels.
_VARIANT, _SENSOR, _LEARNER, _L, _CELLS, _TMAX, _WIDTH, _BITS = range(8)
# Counters kept by the kernels.
_ENTRIES, _UPDATED, _INSERTED = range(3)


MAX_EPISODES = 2**31 - 1
"""Most episodes of one run: ``episodes.parquet`` numbers them in 32 bits."""


@dataclass(frozen=True)
class TabularConfig:
    """One tabular learning run; the defaults are the authors' protocol for the paper's figures."""

    variant: str = "standard"
    """``standard``, ``lookahead``, ``deictic`` or ``ground`` (module docstring)."""
    sensor: str | None = None
    """Observation of ``standard`` HSA: ``reduced`` (the paper's runs; the default), ``full`` or
    ``faulty``.  Other variants have a fixed encoding and take none."""
    learner: str = "sarsa"
    """``sarsa``, ``qlearning`` or ``mc``."""
    m: int = 16
    """Grid side, a power of two."""
    n: int = 3
    """Number of pegs and of disks."""
    episodes: int = 500_000
    """Episodes in the run."""
    alpha: float = 0.02
    """Step size, in (0, 1]."""
    gamma: float = 1.0
    """Discount per decision (levels included), in [0, 1]."""
    epsilon: float = 0.0
    """Probability of a uniformly random action instead of the greedy one, in [0, 1]."""
    tmax: int | None = None
    """Overt stages per episode, 1..1000; ``None`` means the paper's ``2 n`` (and ``2 n`` is kept as ``None``)."""

    def __post_init__(self) -> None:
        if self.variant not in VARIANTS:
            raise ValueError(f"unknown variant {self.variant!r}; choose one of {', '.join(VARIANTS)}")
        if self.variant == "standard":
            if self.sensor is None:
                object.__setattr__(self, "sensor", "reduced")
            elif self.sensor not in SENSORS:
                raise ValueError(f"unknown sensor {self.sensor!r}; choose one of {', '.join(SENSORS)}")
        elif self.sensor is not None:
            raise ValueError(f"sensor applies to variant 'standard' only, not {self.variant!r}")
        if self.learner not in LEARNERS:
            raise ValueError(f"unknown learner {self.learner!r}; choose one of {', '.join(LEARNERS)}")
        if Grid(self.m, self.n, self.tmax).tmax == 2 * self.n:
            object.__setattr__(self, "tmax", None)   # one spelling of the paper's horizon: same name, same records
        if not isinstance(self.episodes, (int, np.integer)) or self.episodes < 1:
            raise ValueError(f"episodes must be an integer >= 1, got {self.episodes!r}")
        if self.episodes > MAX_EPISODES:
            raise ValueError(f"episodes must be at most {MAX_EPISODES:,} (episodes are numbered in 32 bits), "
                             f"got {self.episodes:,}")
        if not 0.0 < self.alpha <= 1.0:
            raise ValueError(f"alpha must be in (0, 1], got {self.alpha}")
        if not 0.0 <= self.gamma <= 1.0:
            raise ValueError(f"gamma must be in [0, 1], got {self.gamma}")
        if not 0.0 <= self.epsilon <= 1.0:
            raise ValueError(f"epsilon must be in [0, 1], got {self.epsilon}")

    @property
    def name(self) -> str:
        """Short label, e.g. ``standard-reduced-sarsa``; the runner seeds and files realizations by it."""
        parts = [self.variant] + ([self.sensor] if self.sensor else []) + [self.learner]
        return "-".join(parts + ([f"tmax{self.tmax}"] if self.tmax else []))

    @property
    def grid(self) -> Grid:
        return Grid(self.m, self.n, self.tmax)

    def to_dict(self) -> dict:
        """The fields; ``tmax`` only where it is not the paper's (records of the paper's horizon stay as they were)."""
        d = asdict(self)
        if d["tmax"] is None:
            del d["tmax"]
        return d


@dataclass(frozen=True)
class EpisodeLog:
    """What a run records per episode."""

    returns: np.ndarray
    """Sum of rewards (int16)."""
    placed: np.ndarray
    """Pegs standing on disks at the end (int8)."""
    entries_updated: np.ndarray
    """Table entries updated at least once so far (int64)."""
    entries_inserted: np.ndarray
    """Table entries in the authors' semantics so far: every entry greedy selection looked up (int64)."""

    def columns(self) -> dict[str, np.ndarray]:
        """Named columns, ready for ``pandas.DataFrame``."""
        return {"return": self.returns, "placed": self.placed, "entries_updated": self.entries_updated,
                "entries_inserted": self.entries_inserted}


@dataclass(frozen=True)
class Trace:
    """Every decision of some episodes, to replay them in the Gymnasium environments."""

    pegs: np.ndarray
    """Initial pegs per episode, ``[episodes, n]``."""
    disks: np.ndarray
    """Disks per episode, ``[episodes, n]``."""
    actions: np.ndarray
    """Action of each decision (octant, or cell for deictic and ground), ``[episodes, decisions]``."""
    rewards: np.ndarray
    """Reward after each decision, ``[episodes, decisions]``."""


class Tables(NamedTuple):
    """Every array a learner keeps, handed to the kernels as one argument (numba types it as a tuple)."""

    slots: np.ndarray
    """The state index's slots (:mod:`hsa_theory.hash_index`)."""
    keys: np.ndarray
    """The state index's keys, one row per state."""
    imeta: np.ndarray
    """The state index's row count."""
    q: np.ndarray
    """Value of each entry (float64): ``row * width + code``, or a ground state's chained entries."""
    flags: np.ndarray
    """Per entry: :data:`INSERTED` and :data:`UPDATED` bits (uint8)."""
    head: np.ndarray
    """Ground MDP: first entry of each state's chain (-1: none); empty for the HSA variants."""
    nxt: np.ndarray
    """Ground MDP: next entry in the chain."""
    act: np.ndarray
    """Ground MDP: the cell of each entry."""
    counts: np.ndarray
    """Counters: entries stored (ground), updated, inserted."""


class Params(NamedTuple):
    """A run's settings for the kernels: integers ``ip`` (layout ``_VARIANT``, ``_SENSOR``, ...) and
    floats ``fp`` (alpha, gamma, epsilon)."""

    ip: np.ndarray
    fp: np.ndarray


# ----------------------------------------------------------------------------------- numba kernels
@njit(cache=True, inline="always")
def initial_value(t: int, tmax: int) -> float:
    """Optimistic value of a never-seen entry at overt time ``t``: ``ceil((tmax - t) / 2)``."""
    return float((tmax - t + 1) // 2)


@njit(cache=True, inline="always")
def _uniform(rng, k: int) -> int:
    """A uniform integer in ``0..k-1`` from one double (``rng.integers`` costs 15x more in numba)."""
    return min(int(rng.random() * k), k - 1)


@njit(cache=True, inline="always")
def choose(vals: np.ndarray, n: int, rng, epsilon: float) -> tuple[int, float]:
    """``(action, max value)``: epsilon-greedy on ``vals``, greedy ties broken uniformly at random.

    Ties are numbered in action order and one uniform draw picks among them; no draw is made
    when the maximum is unique or ``epsilon`` is 0, so the stream of random numbers is fixed.
    """
    vmax = vals[0]
    first = 0
    k = 1
    for i in range(1, n):
        v = vals[i]
        if v > vmax:
            vmax = v
            first = i
            k = 1
        elif v == vmax:
            k += 1
    if epsilon > 0.0 and rng.random() < epsilon:
        return _uniform(rng, n), vmax
    if k == 1:
        return first, vmax
    j = _uniform(rng, k)
    for i in range(first, n):
        if vals[i] == vmax:
            if j == 0:
                return i, vmax
            j -= 1
    return first, vmax


@njit(cache=True, inline="always")
def _sorted_into(src: np.ndarray, hand: int, out: np.ndarray, start: int) -> None:
    """Write ``src`` (HAND read as ``hand``) sorted ascending into ``out[start:]``."""
    n = src.shape[0]
    for i in range(n):
        v = src[i] if src[i] != HAND else hand
        j = start + i
        while j > start and out[j - 1] > v:
            out[j] = out[j - 1]
            j -= 1
        out[j] = v


@njit(cache=True)
def _ground_key(pegs, disks, t, n_cells, bits, items, kbuf) -> None:
    """Pack ``(sorted pegs, sorted disks, t)`` into the words of ``kbuf``, ``bits`` per item."""
    n = pegs.shape[0]
    _sorted_into(pegs, n_cells, items, 0)
    _sorted_into(disks, n_cells, items, n)
    items[2 * n] = t
    per = 63 // bits
    for w in range(kbuf.shape[0]):
        word = 0
        for i in range(w * per, min((w + 1) * per, 2 * n + 1)):
            word = (word << bits) | items[i]
        kbuf[w] = word


@njit(cache=True)
def _key(variant, sensor, gp, gd, gpd, ge, level, h, t) -> int:
    """One-word key of an HSA (``level`` ignored by deictic) state from its masks."""
    if variant == DEICTIC:
        return h | (t << 1)
    if variant == LOOKAHEAD:
        return level | (h << 8) | (t << 9)
    c0, c1, c2, c3 = channels(sensor, gp, gd, gpd, ge)
    return c0 | (c1 << 8) | (c2 << 16) | (c3 << 24) | (level << 32) | (h << 40) | (t << 41)


@njit(cache=True, inline="always")
def _mark(flags, counts, e) -> None:
    """Count entry ``e`` as inserted the first time greedy selection looks it up."""
    if flags[e] == 0:
        flags[e] = INSERTED
        counts[_INSERTED] += 1


@njit(cache=True)
def _lookahead_values(row, v0, gp, gd, q, flags, counts, codes, vals, mark) -> None:
    """Values and entries of the 8 octants, each scored by its code (:func:`octant_code`)."""
    for a in range(8):
        e = row * 4 + octant_code(gp, gd, a)
        codes[a] = e
        vals[a] = q[e] if row >= 0 else v0
        if mark and row >= 0:
            _mark(flags, counts, e)


@njit(cache=True)
def _deictic_values(row, v0, pegs, disks, q, flags, counts, codes, vals, mark) -> None:
    """Values and entries of every cell, each scored by its :func:`cell_code`.

    Every cell is scanned; ``cell_code`` is evaluated at the cells holding an object, since it
    is 0 (empty) everywhere else."""
    na = vals.shape[0]
    for c in range(na):
        codes[c] = row * 4
        vals[c] = q[row * 4] if row >= 0 else v0
    distinct = 0
    for i in range(2 * pegs.shape[0]):
        c = pegs[i] if i < pegs.shape[0] else disks[i - pegs.shape[0]]
        if c == HAND or codes[c] != row * 4:
            continue
        distinct += 1
        codes[c] = row * 4 + cell_code(pegs, disks, c)
        vals[c] = q[codes[c]] if row >= 0 else v0
        if mark and row >= 0:
            _mark(flags, counts, codes[c])
    if mark and row >= 0 and distinct < na:
        _mark(flags, counts, row * 4)


@njit(cache=True)
def _ground_values(row, v0, q, head, nxt, act, codes, vals, na) -> None:
    """Values of every cell in a ground state: stored entries, the optimistic value elsewhere
    (``codes`` -1: not stored)."""
    for c in range(na):
        vals[c] = v0
        codes[c] = -1
    e = head[row] if row >= 0 else -1
    while e >= 0:
        vals[act[e]] = q[e]
        codes[act[e]] = e
        e = nxt[e]


@njit(cache=True, inline="always")
def _learn(q, flags, counts, e, target, alpha) -> None:
    q[e] += alpha * (target - q[e])
    if flags[e] & UPDATED == 0:
        flags[e] |= UPDATED
        counts[_UPDATED] += 1


@njit(cache=True)
def _episodes(params, tables, rng, n_ep, out, trace, peek=None) -> int:
    """Run up to ``n_ep`` episodes, learning online; returns how many ran (fewer when a table
    needs to grow first).  ``params``: :class:`Params`; ``tables``: :class:`Tables`.  Per-episode
    records go to ``out`` (returns, placed, entries updated, entries inserted); with non-empty
    ``trace`` arrays (pegs, disks, actions, rewards) the episodes are also traced.

    With ``peek = (state, vals)`` (``state``: pegs, disks, t, level, prefix) it instead writes the
    values of every action at that state into ``vals`` and changes nothing, so that reading a table
    (:meth:`TabularLearner.action_values`) and learning key states and read values in the same lines.
    Called without ``peek``, numba compiles a version with those branches pruned (``peek is None``
    is decided at compile time); a helper function shared by both cost 8 % to 2x per
    episode when measured (numba's reference counts on a helper's array arguments)."""
    ip, fp = params
    slots, keys, imeta, q, flags, head, nxt, act, counts = tables
    out_ret, out_placed, out_upd, out_ins = out
    tr_pegs, tr_disks, tr_act, tr_rew = trace
    variant, learner, L, n_cells, tmax = ip[_VARIANT], ip[_LEARNER], ip[_L], ip[_CELLS], ip[_TMAX]
    alpha, gamma, epsilon = fp[0], fp[1], fp[2]
    n = tr_pegs.shape[1]
    hsa = variant == STANDARD or variant == LOOKAHEAD
    per_episode = tmax * L if hsa else tmax
    na = 8 if hsa else n_cells
    pegs = np.empty(n, np.int64)
    disks = np.empty(n, np.int64)
    kbuf = np.empty(keys.shape[1], np.int64)
    items = np.empty(2 * n + 1, np.int64)
    codes = np.empty(na, np.int64)
    vals = np.empty(na, np.float64)
    traj = np.empty(per_episode, np.int64)
    rews = np.empty(per_episode, np.float64)
    tracing = tr_act.shape[0] > 0
    for i in range(n_ep):
        t, level, prefix, k, prev, prev_r, ret = 0, 1, 0, 0, -1, 0.0, 0
        if peek is not None:
            pegs[:] = peek[0][:n]
            disks[:] = peek[0][n:2 * n]
            t, level, prefix = peek[0][2 * n], peek[0][2 * n + 1], peek[0][2 * n + 2]
        else:
            if not has_room(slots, keys, imeta, per_episode) or (variant == GROUND and counts[_ENTRIES] + tmax > q.shape[0]):
                return i
            sample_initial(rng, n_cells, pegs, disks)
        if tracing:
            tr_pegs[i] = pegs
            tr_disks[i] = disks
        while t < tmax:
            # the state's row, new rows at the optimistic value
            gp, gd, gpd, ge = full_masks(pegs, disks, level, prefix, L) if hsa else (0, 0, 0, 0)
            if variant == GROUND:
                _ground_key(pegs, disks, t, n_cells, ip[_BITS], items, kbuf)
            else:
                kbuf[0] = _key(variant, ip[_SENSOR], gp, gd, gpd, ge, level, 1 if held_peg(pegs) >= 0 else 0, t)
            if peek is not None:
                row, new = find(slots, keys, kbuf), False
            else:
                row, new = find_or_insert(slots, keys, imeta, kbuf)
            v0 = initial_value(t, tmax)
            if variant == STANDARD:
                base = row * 8
                if new:
                    counts[_INSERTED] += 8
                    for a in range(8):
                        q[base + a] = v0
                        flags[base + a] = INSERTED
                for a in range(8):
                    vals[a] = q[base + a]
                if peek is not None:
                    if row < 0:
                        vals[:] = v0
            elif variant == GROUND:
                if new:
                    head[row] = -1
                _ground_values(row, v0, q, head, nxt, act, codes, vals, na)
            else:
                if new:
                    for c in range(4):
                        q[row * 4 + c] = v0
                        flags[row * 4 + c] = 0
                mark = peek is None  # a greedy lookup inserts, a peek changes nothing
                if variant == LOOKAHEAD:
                    _lookahead_values(row, v0, gp, gd, q, flags, counts, codes, vals, mark)
                else:
                    _deictic_values(row, v0, pegs, disks, q, flags, counts, codes, vals, mark)
            if peek is not None:
                peek[1][:] = vals
                return 0
            # the decision and its entry (a ground entry is stored when first chosen)
            a, vmax = choose(vals, na, rng, epsilon)
            if variant == STANDARD:
                e = row * 8 + a
            else:
                e = codes[a]
                if e < 0:
                    e = counts[_ENTRIES]
                    counts[_ENTRIES] = e + 1
                    q[e] = v0
                    flags[e] = INSERTED
                    act[e] = a
                    nxt[e] = head[row]
                    head[row] = e
            # learning: the previous decision bootstraps from this one
            if learner == MC:
                traj[k] = e
            elif prev >= 0:
                _learn(q, flags, counts, prev, prev_r + gamma * (q[e] if learner == SARSA else vmax), alpha)
            # the world moves
            if hsa:
                r, t, level, prefix = hsa_step(pegs, disks, t, level, prefix, a, L)
            else:
                r = move_effect(pegs, disks, a)
                t += 1
            if tracing:
                tr_act[i, k] = a
                tr_rew[i, k] = r
            rews[k] = r
            k += 1
            ret += r
            prev, prev_r = e, float(r)
        if learner == MC:
            g = 0.0
            for j in range(k - 1, -1, -1):
                g = rews[j] + gamma * g
                _learn(q, flags, counts, traj[j], g, alpha)
        else:
            _learn(q, flags, counts, prev, prev_r, alpha)  # the value after the last stage is 0
        out_ret[i] = ret
        out_placed[i] = placed_count(pegs, disks)
        out_upd[i] = counts[_UPDATED]
        out_ins[i] = imeta[0] * n_cells if variant == GROUND else counts[_INSERTED]
    return n_ep


# ------------------------------------------------------------------------------------ Python face
class TabularLearner:
    """A tabular learner and its tables; :meth:`run` continues learning where the last call stopped.

    ``seed`` (an int or a ``numpy.random.SeedSequence``) seeds the one generator behind initial
    scenes, tie-breaking and exploration.
    """

    def __init__(self, config: TabularConfig, seed: int | np.random.SeedSequence):
        self.config = config
        self.rng = np.random.default_rng(seed)
        g = config.grid
        v = VARIANTS.index(config.variant)
        self._hsa = v in (STANDARD, LOOKAHEAD)
        width = {STANDARD: 8, LOOKAHEAD: 4, DEICTIC: 4, GROUND: 0}[v]
        bits = max(int(g.n_cells).bit_length(), int(g.tmax).bit_length())  # cells, the hand code n_cells, t
        key_words = 1 if v != GROUND else math.ceil((2 * g.n + 1) / (63 // bits))
        self._params = Params(np.array([v, SENSORS.index(config.sensor) if config.sensor else -1,
                                        LEARNERS.index(config.learner), g.L if self._hsa else 1, g.n_cells, g.tmax,
                                        width, bits], np.int64),
                              np.array([config.alpha, config.gamma, config.epsilon], np.float64))
        rows = {STANDARD: 1 << 14, LOOKAHEAD: 64, DEICTIC: 16, GROUND: 1 << 12}[v]
        slots, keys, imeta = new_index(key_words, rows)
        rows = keys.shape[0]
        entries = rows * width if width else rows
        self._tables = Tables(slots, keys, imeta, q=np.zeros(entries, np.float64), flags=np.zeros(entries, np.uint8),
                              head=np.full(rows if v == GROUND else 0, -1, np.int64),
                              nxt=np.zeros(entries if v == GROUND else 0, np.int64),
                              act=np.zeros(entries if v == GROUND else 0, np.int64), counts=np.zeros(3, np.int64))
        self.episodes_done = 0

    @property
    def decisions_per_episode(self) -> int:
        g = self.config.grid
        return g.tmax * g.L if self._hsa else g.tmax

    def _make_room(self) -> None:
        per, t, ip = self.decisions_per_episode, self._tables, self._params.ip
        if not has_room(t.slots, t.keys, t.imeta, per):
            slots, keys = grown(t.slots, t.keys, t.imeta)
            rows = keys.shape[0]
            if ip[_VARIANT] == GROUND:
                t = t._replace(slots=slots, keys=keys, head=grow_rows(t.head, rows, -1))
            else:
                t = t._replace(slots=slots, keys=keys, q=grow_rows(t.q, rows * ip[_WIDTH], 0.0),
                               flags=grow_rows(t.flags, rows * ip[_WIDTH], 0))
        if ip[_VARIANT] == GROUND and t.counts[_ENTRIES] + per > t.q.shape[0]:
            e = 2 * t.q.shape[0]
            t = t._replace(q=grow_rows(t.q, e, 0.0), flags=grow_rows(t.flags, e, 0), nxt=grow_rows(t.nxt, e, -1),
                           act=grow_rows(t.act, e, 0))
        self._tables = t

    def run(self, episodes: int | None = None, progress: Callable[[int], None] | None = None,
            chunk: int = 10_000, trace: bool = False) -> EpisodeLog | tuple[EpisodeLog, Trace]:
        """Learn for ``episodes`` more episodes (default: the config's), calling ``progress(k)``
        after every ``chunk`` episodes; with ``trace`` also return every decision."""
        episodes = self.config.episodes if episodes is None else int(episodes)
        n, d = self.config.n, self.decisions_per_episode
        out = (np.zeros(episodes, np.int16), np.zeros(episodes, np.int8), np.zeros(episodes, np.int64),
               np.zeros(episodes, np.int64))
        te = episodes if trace else 0  # empty trace arrays still tell the kernel n
        tr = Trace(np.zeros((te, n), np.int64), np.zeros((te, n), np.int64), np.zeros((te, d), np.int64),
                   np.zeros((te, d), np.int64))
        done = 0
        while done < episodes:
            todo = min(chunk, episodes - done)
            s = slice(done, done + todo)
            ts = s if trace else slice(0, 0)
            got = _episodes(self._params, self._tables, self.rng, todo, tuple(o[s] for o in out),
                            (tr.pegs[ts], tr.disks[ts], tr.actions[ts], tr.rewards[ts]))
            done += got
            self.episodes_done += got
            if got < todo:
                self._make_room()
            if progress is not None and got:
                progress(got)
        log = EpisodeLog(*out)
        return (log, tr) if trace else log

    def action_values(self, pegs, disks, t: int, level: int = 1, prefix: int = 0) -> np.ndarray:
        """Current values of every action (8 octants, or ``m^3`` cells) in a state; changes nothing.

        Unseen entries read as the optimistic initial value.  ``level`` and ``prefix`` are
        ignored by deictic and ground."""
        if not 0 <= t < self.config.grid.tmax:
            raise ValueError(f"t must be in [0, {self.config.grid.tmax}): the overt stages of a tmax = "
                             f"{self.config.grid.tmax} episode; got {t}")
        n = self.config.n
        state = np.concatenate([np.asarray(pegs, np.int64).reshape(n), np.asarray(disks, np.int64).reshape(n),
                                np.array([t, level, prefix], np.int64)])
        vals = np.empty(8 if self._hsa else self.config.grid.n_cells, np.float64)
        out = (np.zeros(1, np.int16), np.zeros(1, np.int8), np.zeros(1, np.int64), np.zeros(1, np.int64))
        d = self.decisions_per_episode
        tr = (np.zeros((0, n), np.int64), np.zeros((0, n), np.int64), np.zeros((0, d), np.int64), np.zeros((0, d), np.int64))
        _episodes(self._params, self._tables, self.rng, 1, out, tr, (state, vals))
        return vals

    @property
    def n_states(self) -> int:
        """States in the table."""
        return int(self._tables.imeta[0])

    @property
    def table_bytes(self) -> int:
        """Memory held by the tables (allocated capacity)."""
        t = self._tables
        return sum(a.nbytes for a in (t.slots, t.keys, t.q, t.flags, t.head, t.nxt, t.act))
