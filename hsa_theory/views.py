"""The public views a user's abstraction ``phi`` reads, and :class:`Abstraction`, its declaration.

An abstraction of the augmented MDP is a function of a :class:`DecisionView`: what the HSA agent
could observe at one decision.  By the symmetry of the rules (cells enter them only through "peg
here?" and "disk here?") Q* at a decision depends on nothing else but how many pegs are placed, so
the view holds everything an observation *can* sensibly depend on:

* ``level`` (1..L), ``t`` (overt stage, 0..tmax-1), ``holding`` (a peg in hand);
* ``octants``: 8 :class:`Contents`, in the octant order of :mod:`hsa_theory.grid`
  (``a = 4 bx + 2 by + bz``), each saying whether the octant holds an unplaced peg, an unoccupied
  disk, a placed peg (a peg on a disk) and an empty cell.

``phi(view)`` returns any hashable; two decisions are in one class when ``phi`` says so (so a
``phi`` that ignores ``t`` merges stages).  A state-action abstraction (like Lookahead HSA) also
names each action by ``action_key(view, a)``; the agent then tells actions apart only by their keys.
A *ground* abstraction (like Deictic Image Mapping) reads a :class:`GroundView` of a ground state
instead and keys each cell by its :class:`Contents` (exactly one field true).

On grids small enough to enumerate, an abstraction may read the concrete state instead: a
:class:`StateView` (every peg and disk cell, what the hand holds, and the focus), declared by
``Abstraction(phi, state=True)``.  It is decided over every reachable augmented state, one by one
(:data:`hsa_theory.verify.STATE_VIEW_LIMIT`).

>>> full = Abstraction(lambda v: (v.holding, v.t, v.level, tuple(o.bits for o in v.octants)), name="full")
>>> v = DecisionView(level=1, t=0, holding=False, octants=(CONTENTS[G_P | G_E],) + (CONTENTS[G_E],) * 7)
>>> v.octants[0]
Contents(unplaced_peg=True, free_disk=False, placed_peg=False, empty=True)
>>> full.phi(v)
(False, 0, 1, (9, 8, 8, 8, 8, 8, 8, 8))
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable, Hashable, NamedTuple

import numpy as np

from .grid import Grid, focus_box as grid_focus_box
from .sensors import G_D, G_E, G_P, G_PD, SENSORS, SIGMA

__all__ = ["Abstraction", "Contents", "DecisionView", "GroundView", "StateView", "CONTENTS", "G_P", "G_D", "G_PD", "G_E",
           "decision_view", "state_view", "load_abstraction", "BadAbstraction", "call_on_views", "BUILTIN"]


class _Fields(NamedTuple):
    unplaced_peg: bool
    free_disk: bool
    placed_peg: bool
    empty: bool


class Contents(_Fields):
    """Which kinds of cell a region (an octant, the grid, one cell) holds; ``bits`` holds the four fields
    as bits ``G_P | G_D | G_PD | G_E`` (the ``full`` sensor's code of an octant), computed once."""

    def __new__(cls, unplaced_peg: bool, free_disk: bool, placed_peg: bool, empty: bool) -> "Contents":
        self = super().__new__(cls, bool(unplaced_peg), bool(free_disk), bool(placed_peg), bool(empty))
        self.bits = G_P * self[0] | G_D * self[1] | G_PD * self[2] | G_E * self[3]
        return self

    @classmethod
    def _make(cls, iterable) -> "Contents":
        return cls(*iterable)


CONTENTS = tuple(Contents(bool(s & G_P), bool(s & G_D), bool(s & G_PD), bool(s & G_E)) for s in range(16))
"""The 16 :class:`Contents`, indexed by their :attr:`~Contents.bits`."""


class DecisionView(NamedTuple):
    """One HSA decision as an abstraction sees it (see the module docstring)."""

    level: int
    t: int
    holding: bool
    octants: tuple[Contents, ...]


class GroundView(NamedTuple):
    """One ground-MDP decision (a single level over every cell): stage, hand and the grid's contents."""

    t: int
    holding: bool
    grid: Contents


class StateView(NamedTuple):
    """One concrete augmented state: what a ``state=True`` abstraction reads.

    Cells are numbered as in :mod:`hsa_theory.grid` (Morton order: ``cell_xyz(c, L)`` gives the
    coordinates, ``L = log2 m``).  ``pegs``: the cells of the pegs on the grid (a peg in the hand is
    not among them; ``holding`` says), sorted; ``disks``: the disk cells, sorted.  ``focus``: the
    octants chosen at levels ``1 .. level - 1`` (empty at level 1, where the focus is the whole grid).

    >>> s = StateView(m=4, level=2, t=1, holding=True, pegs=(), disks=(9,), focus=(1,))
    >>> s.focus_box, s.cells[9], s.decision.octants[1].free_disk
    (((0, 0, 2), 2), Contents(unplaced_peg=False, free_disk=True, placed_peg=False, empty=False), True)
    """

    m: int
    level: int
    t: int
    holding: bool
    pegs: tuple[int, ...]
    disks: tuple[int, ...]
    focus: tuple[int, ...]

    @property
    def cells(self) -> tuple[Contents, ...]:
        """Each cell's :class:`Contents` (exactly one field true), in cell order."""
        bits = [G_E] * self.m ** 3
        for d in self.disks:
            bits[d] = G_D
        for p in self.pegs:
            bits[p] = G_PD if bits[p] == G_D else G_P
        return tuple(CONTENTS[b] for b in bits)

    @property
    def focus_box(self) -> tuple[tuple[int, int, int], int]:
        """The focus cube's corner ``(x, y, z)`` and side, in cells."""
        return grid_focus_box(self.level, _prefix(self.focus), self.m.bit_length() - 1)

    @property
    def decision(self) -> "DecisionView":
        """The :class:`DecisionView` of this state (what a decision abstraction would read)."""
        pegs = list(self.pegs) + [-1] * self.holding
        return decision_view(Grid(self.m, len(self.disks)), pegs, self.disks, self.t, self.level, _prefix(self.focus))


def _prefix(focus: tuple[int, ...]) -> int:
    p = 0
    for a in focus:
        p = 8 * p + a
    return p


def state_view(grid, pegs, disks, t: int, level: int, prefix: int) -> StateView:
    """The :class:`StateView` of a concrete augmented state (``pegs``: cells, ``-1`` in hand).

    >>> from hsa_theory import Grid
    >>> state_view(Grid(4, 1), pegs=[-1], disks=[9], t=1, level=2, prefix=1)
    StateView(m=4, level=2, t=1, holding=True, pegs=(), disks=(9,), focus=(1,))
    """
    focus = tuple((prefix >> (3 * k)) & 7 for k in reversed(range(level - 1)))
    return StateView(grid.m, int(level), int(t), any(c < 0 for c in pegs), tuple(sorted(int(c) for c in pegs if c >= 0)),
                     tuple(sorted(int(c) for c in disks)), focus)


@dataclass(frozen=True)
class Abstraction:
    """A user's abstraction: ``phi`` of a view, optionally an ``action_key`` per action, and a name.

    ``ground=False``: ``phi(DecisionView)`` and ``action_key(DecisionView, octant)``;
    ``ground=True``: ``phi(GroundView)`` and ``action_key(GroundView, Contents of the cell)``
    (required: a ground abstraction always names cells by a key);
    ``state=True``: ``phi(StateView)`` and ``action_key(StateView, octant)``, decided state by state on
    grids small enough to enumerate (:data:`hsa_theory.verify.STATE_VIEW_LIMIT`).
    """

    phi: Callable[..., Hashable]
    action_key: Callable[..., Hashable] | None = None
    ground: bool = False
    name: str | None = None
    state: bool = False

    def __post_init__(self) -> None:
        if not callable(self.phi):
            raise ValueError(f"phi must be callable, got {type(self.phi).__name__}")
        if self.action_key is not None and not callable(self.action_key):
            raise ValueError(f"action_key must be callable, got {type(self.action_key).__name__}")
        if self.ground and self.action_key is None:
            raise ValueError("a ground abstraction needs an action_key (the key of each cell)")
        if self.ground and self.state:
            raise ValueError("an abstraction reads a ground view or a concrete-state view, not both")
        if self.name is None:
            object.__setattr__(self, "name", getattr(self.phi, "__name__", "phi"))


def load_abstraction(spec: str) -> Abstraction:
    """The abstraction named ``FILE.py:NAME`` or ``module:NAME`` (``hsa verify --abstraction``).

    ``NAME`` is an :class:`Abstraction` or a function of a :class:`DecisionView` (so a concrete-state or
    ground abstraction is an :class:`Abstraction` in the file, ``NAME = Abstraction(f, state=True)``); anything missing,
    unloadable or of another kind is refused with one line (``ValueError``).
    """
    import importlib
    import importlib.util
    import sys
    from pathlib import Path

    where, sep, name = spec.rpartition(":")
    if not sep or not where or not name.isidentifier():
        raise ValueError(f"--abstraction takes FILE.py:NAME or module:NAME, got {spec!r}")
    try:
        if where.endswith(".py"):
            path = Path(where)
            if not path.is_file():
                raise ValueError(f"no such file: {where}")
            mod_spec = importlib.util.spec_from_file_location(f"_hsa_abstraction_{path.stem}", path)
            module = importlib.util.module_from_spec(mod_spec)
            sys.modules[mod_spec.name] = module   # (a dataclass in the file looks its module up there)
            try:
                mod_spec.loader.exec_module(module)
            except BaseException:
                del sys.modules[mod_spec.name]
                raise
        else:
            module = importlib.import_module(where)
    except ValueError:
        raise
    except ModuleNotFoundError as e:
        raise ValueError(f"cannot load {spec!r}: no module named {e.name!r}") from e
    except Exception as e:  # the user's file failed to run
        raise ValueError(f"cannot load {spec!r}: {type(e).__name__} ({' '.join(str(e).split())})") from e
    if not hasattr(module, name):
        raise ValueError(f"{where} has no {name!r}")
    obj = getattr(module, name)
    if isinstance(obj, Abstraction):   # a lambda's is named by the file
        return obj if obj.name != "<lambda>" else replace(obj, name=name)
    if callable(obj):
        return Abstraction(obj, name=name)
    raise ValueError(f"{spec} is a {type(obj).__name__}, not a function or an Abstraction")


def decision_view(grid, pegs, disks, t: int, level: int, prefix: int) -> DecisionView:
    """The :class:`DecisionView` of a concrete augmented state (``pegs``: cells, ``-1`` in hand).

    >>> from hsa_theory import Grid
    >>> v = decision_view(Grid(4, 1), pegs=[-1], disks=[9], t=1, level=1, prefix=0)
    >>> v.holding, [o.bits for o in v.octants]
    (True, [8, 10, 8, 8, 8, 8, 8, 8])
    """
    L = grid.L
    shift = 3 * (L - level)
    per = 8 ** (L - level)
    pegs_on = {int(c) for c in pegs if c >= 0}
    disks_on = {int(c) for c in disks}
    bits = [0] * 8
    used = [0] * 8
    for c in pegs_on | disks_on:
        if c >> (shift + 3) != prefix:
            continue
        a = (c >> shift) & 7
        bits[a] |= G_PD if c in pegs_on and c in disks_on else G_P if c in pegs_on else G_D
        used[a] += 1
    return DecisionView(level, t, any(c < 0 for c in pegs),
                        tuple(CONTENTS[b | (G_E if used[a] < per else 0)] for a, b in enumerate(bits)))


# ----------------------------------------------------------------------------- calling a user's functions
class BadAbstraction(ValueError):
    """A user's ``phi`` or ``action_key`` that raised, returned an unhashable, or is not a function of its view."""


SAMPLE = 32
"""Views on which a user's functions are called a second time, to check that they are functions of the view."""


def call_on_views(fn: Callable, args: list[tuple], what: str) -> tuple[np.ndarray, list]:
    """``fn(*a)`` for every ``a`` as class numbers (:func:`_number`) and the distinct results.

    A call that raises or an unhashable result is refused with one line; then a second call on
    :data:`SAMPLE` fresh copies of the arguments must give equal results (a function of the view).
    """
    try:
        out = [fn(*a) for a in args]
    except Exception as e:  # the user's code: any failure is theirs, reported in one line
        bad = next(a for a in args if not _calls_cleanly(fn, a))
        raise BadAbstraction(f"{what} raised {type(e).__name__} ({' '.join(str(e).split())}) on {_brief(bad)}") from e
    try:
        distinct = list(dict.fromkeys(out))
    except TypeError:
        k, a = next((k, a) for k, a in zip(out, args) if not _hashable(k))
        raise BadAbstraction(f"{what} returned an unhashable {type(k).__name__} on {_brief(a)}; "
                             f"return a tuple, number or string") from None
    rng = np.random.default_rng(0)
    for r in rng.choice(len(args), size=min(SAMPLE, len(args)), replace=False):
        fresh = tuple(_copy(x) for x in args[r])
        try:
            again = fn(*fresh)
        except Exception as e:
            raise BadAbstraction(f"{what} raised {type(e).__name__} ({' '.join(str(e).split())}) on a second call "
                                 f"with {_brief(fresh)}") from e
        if not (again == out[r] and _hashable(again) and hash(again) == hash(out[r])):
            raise BadAbstraction(f"{what} returned {out[r]!r} and then {again!r} for the same view "
                                 f"{_brief(fresh)}; it must be a function of the view")
    return _number(out, distinct)


def _calls_cleanly(fn: Callable, a: tuple) -> bool:
    try:
        fn(*a)
    except Exception:
        return False
    return True


def _hashable(k) -> bool:
    try:
        hash(k)
    except TypeError:
        return False
    return True


def _copy(x):
    """An equal, distinct copy of a view (or an octant index)."""
    if isinstance(x, DecisionView):
        return DecisionView(int(x.level), int(x.t), bool(x.holding), tuple(Contents(*o) for o in x.octants))
    if isinstance(x, GroundView):
        return GroundView(int(x.t), bool(x.holding), Contents(*x.grid))
    if isinstance(x, StateView):
        return StateView(int(x.m), int(x.level), int(x.t), bool(x.holding), *(tuple(map(int, c)) for c in x[4:]))
    if isinstance(x, Contents):
        return Contents(*x)
    return int(x)


def _brief(args: tuple) -> str:
    def one(x):
        if isinstance(x, DecisionView):
            return (f"DecisionView(level={x.level}, t={x.t}, holding={x.holding}, "
                    f"octant bits={[o.bits for o in x.octants]})")
        return repr(x)
    return ", ".join(one(x) for x in args)


def _number(keys: list, distinct: list) -> tuple[np.ndarray, list]:
    """Class index of each key, numbering the ``distinct`` keys in sorted order where they are comparable
    (so that a ``phi`` returning a named sensor's own tuple numbers classes as that sensor does)."""
    try:
        distinct = sorted(distinct)
    except TypeError:
        pass
    ids = dict(zip(distinct, range(len(distinct))))
    return np.fromiter(map(ids.__getitem__, keys), np.int64, len(keys)), distinct


def _sensor_phi(name: str) -> Callable[[DecisionView], Hashable]:
    sig = SIGMA[name]
    return lambda v: (v.holding, v.t, v.level, tuple(int(sig[o.bits]) for o in v.octants))


BUILTIN = {**{s: Abstraction(_sensor_phi(s), name=s) for s in SENSORS},
           "lookahead": Abstraction(lambda v: (v.holding, v.t, v.level),
                                    action_key=lambda v, a: v.octants[a].unplaced_peg + 2 * v.octants[a].free_disk,
                                    name="lookahead"),
           "deictic": Abstraction(lambda v: (v.holding, v.t), action_key=lambda v, cell: cell.index(True),
                                  ground=True, name="deictic")}
"""The five built-in abstractions written as :class:`Abstraction` (what the checks that work on explicit
states, :mod:`hsa_theory.hierarchy`, call for a named sensor); each decides as the named one does."""
