"""Gymnasium faces of the tabular worlds; thin wrappers over the kernels in :mod:`hsa_theory.world`.

>>> env = HSAEnv(m=4, n=1, sensor="reduced")
>>> obs, info = env.reset(seed=3)
>>> sorted(obs)
['grids', 'holding', 'level', 't']
>>> obs, reward, terminated, truncated, info = env.step(0)
>>> int(obs["level"]), terminated   # 0-based: now at level 2
(1, False)
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .actions import checked_action
from .draw import draw_state
from .grid import HAND, Grid
from .sensors import CHANNELS, SENSORS, masks
from .world import hsa_step, move_effect, sample_initial


class GroundEnv(gym.Env):
    """The ground MDP of tabular pegs on disks (``gymnasium.make("hsa/TabularGroundPegs-v0")``).

    ## Action Space

    ``Discrete(m^3)``: the Morton index of the cell to move-effect at (:mod:`hsa_theory.grid`).

    ## Observation Space

    ``{"pegs": MultiDiscrete, "disks": MultiDiscrete, "t": Discrete}``: peg and disk cells (a held
    peg is reported as ``m^3``) and the overt stages done.

    ## Starting State

    Disks on distinct cells, then pegs on distinct cells holding no disk, hand empty, ``t = 0``.

    ## Rewards

    +1 placing on an unoccupied disk, -1 removing a placed peg, 0 otherwise.

    ## Episode End

    ``terminated`` when ``t`` reaches ``tmax = 2 n`` (``episode_steps``); never truncated.

    ## Arguments

    ``m`` (grid side, a power of two, default 16), ``n`` (pegs and disks, default 3),
    ``render_mode`` (``None`` or ``"ansi"``).
    """

    metadata = {"render_modes": ["ansi"]}

    def __init__(self, m: int = 16, n: int = 3, render_mode: str | None = None, tmax: int | None = None):
        self.grid = Grid(m, n, tmax)
        self.render_mode = render_mode
        nc = self.grid.n_cells
        self.action_space = spaces.Discrete(nc)
        self.observation_space = spaces.Dict({
            "pegs": spaces.MultiDiscrete(np.full(n, nc + 1)),
            "disks": spaces.MultiDiscrete(np.full(n, nc)),
            "t": spaces.Discrete(self.grid.tmax + 1),
        })
        self.pegs = np.zeros(n, np.int64)
        self.disks = np.zeros(n, np.int64)
        self.t = 0

    @property
    def episode_steps(self) -> int:
        """Steps of every episode: one per overt stage."""
        return self.grid.tmax

    def _obs(self) -> dict:
        pegs = np.where(self.pegs == HAND, self.grid.n_cells, self.pegs)
        return {"pegs": pegs.astype(np.int64), "disks": self.disks.copy(), "t": int(self.t)}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        sample_initial(self.np_random, self.grid.n_cells, self.pegs, self.disks)
        self.t = 0
        return self._obs(), {}

    def step(self, action):
        if self.t >= self.grid.tmax:
            raise RuntimeError("episode is over; call reset()")
        r = move_effect(self.pegs, self.disks, checked_action(self.action_space, action))
        self.t += 1
        return self._obs(), float(r), self.t >= self.grid.tmax, False, {}

    def render(self):
        return draw_state(self.grid, self.pegs, self.disks)


class HSAEnv(gym.Env):
    """The sense-move-effect MDP with HSA constraints, observed through a sensor
    (``gymnasium.make("hsa/TabularHSAPegs-v0")``).

    ## Action Space

    ``Discrete(8)``: an octant of the current focus (see :mod:`hsa_theory.grid`).

    ## Observation Space

    ``level`` (0-based, ``l - 1``), ``t``, ``holding`` and ``grids``, a ``(channels, 8)`` bit array
    of the sensor (``full``, ``reduced`` or ``faulty``, :mod:`hsa_theory.sensors`).

    ## Starting State

    As :class:`GroundEnv`, at level 1 with the whole grid in focus.

    ## Rewards

    0 at levels below ``L``; at level ``L`` the ground reward of the chosen cell.

    ## Episode End

    ``terminated`` when the ``tmax``-th overt stage is done, after ``episode_steps = 2 n L``
    decisions; never truncated.

    ## Arguments

    ``m`` (default 16), ``n`` (default 3), ``sensor`` (default ``"reduced"``), ``render_mode``
    (``None`` or ``"ansi"``).  ``info`` carries the ground state (``pegs``, ``disks``) and the
    focus ``prefix``.
    """

    metadata = {"render_modes": ["ansi"]}

    def __init__(self, m: int = 16, n: int = 3, sensor: str = "reduced", render_mode: str | None = None,
                 tmax: int | None = None):
        if sensor not in SENSORS:
            raise ValueError(f"unknown sensor {sensor!r}; choose one of {', '.join(SENSORS)}")
        self.grid = Grid(m, n, tmax)
        self.sensor = sensor
        self.render_mode = render_mode
        self.action_space = spaces.Discrete(8)
        self.observation_space = spaces.Dict({
            "level": spaces.Discrete(self.grid.L),
            "t": spaces.Discrete(self.grid.tmax + 1),
            "holding": spaces.Discrete(2),
            "grids": spaces.MultiBinary((len(CHANNELS[sensor]), 8)),
        })
        self.pegs = np.zeros(n, np.int64)
        self.disks = np.zeros(n, np.int64)
        self.t, self.level, self.prefix = 0, 1, 0

    @property
    def episode_steps(self) -> int:
        """Steps of every episode: ``L`` decisions per overt stage."""
        return self.grid.tmax * self.grid.L

    def _obs(self) -> dict:
        ms = masks(self.sensor, self.pegs, self.disks, self.level, self.prefix, self.grid.L)
        bits = np.array([[(mk >> a) & 1 for a in range(8)] for mk in ms], dtype=np.int8)
        return {"level": self.level - 1, "t": int(self.t), "holding": int(bool((self.pegs == HAND).any())),
                "grids": bits}

    def _info(self) -> dict:
        return {"pegs": self.pegs.copy(), "disks": self.disks.copy(), "prefix": self.prefix}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        sample_initial(self.np_random, self.grid.n_cells, self.pegs, self.disks)
        self.t, self.level, self.prefix = 0, 1, 0
        return self._obs(), self._info()

    def step(self, action):
        if self.t >= self.grid.tmax:
            raise RuntimeError("episode is over; call reset()")
        r, self.t, self.level, self.prefix = hsa_step(self.pegs, self.disks, self.t, self.level, self.prefix,
                                                      checked_action(self.action_space, action), self.grid.L)
        if self.t >= self.grid.tmax:  # the observation after the end is a fixed, valid one
            self.level, self.prefix = 1, 0
        return self._obs(), float(r), self.t >= self.grid.tmax, False, self._info()

    def render(self):
        return draw_state(self.grid, self.pegs, self.disks, level=self.level, prefix=self.prefix)
