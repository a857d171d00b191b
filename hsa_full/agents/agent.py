"""Acting and learning of one realization's networks, over many scenes of a :class:`~hsa_full.upright.world.Batch`.

Networks are indexed ``[level][h]`` with ``h = 0`` grasp (hand empty, 1-channel input) and
``h = 1`` place (holding, 2 channels: sense image and hand-contents image); each has its own
experience list (:class:`~hsa_full.agents.replay.Replay`) and its own epsilon
``max(eps_min, 1 - |list| / max_experiences)`` (the original's schedule, per network).

* **Standard HSA**: the level's Q-map CNN scores all ``n^3`` cells from one sense image; greedy
  = the first maximum.
* **Lookahead HSA**: each candidate cell is encoded by the height map a crop ``z_l`` centred on it
  would show; the level's scalar critic scores every candidate image in one batch.  Deictic Image
  Mapping is lookahead with one level; candidates are scored in chunks, so any grid fits in memory.

With probability epsilon a level takes a uniform random cell instead (one coin per scene and level).
Learning is Monte Carlo with gamma = 0: every level's experience of an overt stage regresses the
reward of that stage.
"""
from __future__ import annotations

import dataclasses
import time
import warnings
from collections import defaultdict
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import torch

from ..core.levels import HSALevels
from .config import TrainConfig
from .nets import adam, bottles_network, critic, l2_penalty, parameter_count, q_network
from .replay import Replay, replay_capacity
from .symmetry import place_plan, plan, transform_images, turn_hands

GRASP, PLACE = 0, 1
Q_RANGE = ((-1.0, 1.0), (0.0, 1.0))
"""(Q_min, Q_max) per e.e. status for top-n sampling: a grasp earns -1..1, a place 0..1."""
CHUNK = 256
"""Images per network call when scoring candidates: bounds memory for deictic grids, and is faster than
one big call (50 scenes x 64 candidates: 14 ms per decision per scene at 256, 34 ms at 4,096)."""
KEEP = 8192
"""Candidate images kept for the chosen one (larger grids re-render the chosen image instead)."""


class Timers(defaultdict):
    """Seconds spent per activity (``sense``, ``act``, ``world``, ``replay``, ``train``, ...)."""

    def __init__(self):
        super().__init__(float)

    def add(self, key: str, t0: float) -> float:
        t = time.perf_counter()
        self[key] += t - t0
        return t


NATIVE_BF16_FLAGS = ("avx512_bf16", "amx_bf16")
"""CPU flags (``/proc/cpuinfo``) of instructions that compute bfloat16 dot products in hardware."""


def cpu_flags() -> set[str]:
    """The CPU's feature flags from ``/proc/cpuinfo`` (empty where it cannot be read: not Linux)."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


def bfloat16_is_native(device: torch.device) -> bool:
    """Whether bfloat16 autocast runs in hardware on ``device``: a CUDA GPU with bfloat16, or a CPU with
    AVX-512 BF16 or AMX (:data:`NATIVE_BF16_FLAGS`).

    oneDNN's own test (``torch.ops.mkldnn._is_mkldnn_bf16_supported``) is true on any AVX-512 CPU, where it
    emulates bfloat16 without these instructions; emulated, the ``cpu`` presets' training steps were measured
    about 14-fold slower, while with AVX-512 BF16 (an AMD EPYC, one thread) a minibatch step of 64 took 0.4-0.6
    of its float32 time (``benchmarks/bench_agent.py`` times both).
    """
    if device.type == "cuda":
        return bool(torch.cuda.is_bf16_supported())
    return device.type == "cpu" and bool(cpu_flags() & set(NATIVE_BF16_FLAGS))


def resolve_precision(cfg: TrainConfig, device: torch.device | str) -> TrainConfig:
    """``cfg`` with ``precision="auto"`` replaced by what it means on ``device`` (:func:`bfloat16_is_native`):
    done once, before a run records its config, so that records and resume checks compare resolved values.

    >>> from hsa_full.agents.config import preset
    >>> resolve_precision(preset("cpu"), "cpu").precision in ("float32", "bfloat16")
    True
    """
    if cfg.precision != "auto":
        return cfg
    native = bfloat16_is_native(torch.device(device))
    return dataclasses.replace(cfg, precision="bfloat16" if native else "float32")


def make_agent(cfg: TrainConfig, levels: HSALevels, tmax: int, device: torch.device, generator: torch.Generator,
               channels=((0,), (0, 1))) -> "Agent":
    """The agent of ``cfg.variant``: :class:`StandardAgent`, or :class:`LookaheadAgent` for lookahead and deictic.

    >>> from hsa_full.agents.config import preset
    >>> cfg = preset("tiny", variant="deictic", grid=(4,))
    >>> type(make_agent(cfg, cfg.hsa_levels(), 4, torch.device("cpu"), torch.Generator())).__name__
    'LookaheadAgent'
    """
    return _agent_class(cfg)(cfg, levels, tmax, device, generator, channels)


def _agent_class(cfg: TrainConfig) -> type:
    return StandardAgent if cfg.variant == "standard" else LookaheadAgent


def network_parameters(cfg: TrainConfig, levels: HSALevels, channels=((0,), (0, 1))) -> int:
    """Parameters of all the networks ``make_agent`` would build, counted on torch's meta device (nothing
    allocated), for memory estimates before a run starts.

    >>> from hsa_full.agents.config import preset
    >>> cfg = preset("tiny")
    >>> network_parameters(cfg, cfg.hsa_levels()) > 0
    True
    """
    shell = _agent_class(cfg).__new__(_agent_class(cfg))   # only what _network reads
    shell.cfg, shell.levels, shell.channels = cfg, levels, tuple(tuple(c) for c in channels)
    with torch.device("meta"):
        return sum(parameter_count(shell._network(lv, h, None)) for lv in range(levels.n_levels) for h in (GRASP, PLACE))


class Agent:
    """The networks, optimizers and experience lists of one realization (see the module doc).

    The common core; :class:`StandardAgent` and :class:`LookaheadAgent` say what a network scores
    (a Q-map over a level's cells, or one value per candidate image) and so how it acts and learns.
    Build one with :func:`make_agent`.
    """

    renders_own_images: bool = False
    """Whether the agent renders the images it scores (lookahead) instead of reading ``world.images``, which the
    world then need not render after each level (``world.observe``)."""

    def __init__(self, cfg: TrainConfig, levels: HSALevels, tmax: int, device: torch.device,
                 generator: torch.Generator, channels=((0,), (0, 1))):
        """``channels[h]``: the world image channels the grasp (h = 0) and place (h = 1) networks see."""
        cfg = resolve_precision(cfg, device)
        self.cfg, self.levels, self.device = cfg, levels, device
        if cfg.precision == "bfloat16" and not bfloat16_is_native(device):
            warnings.warn("bfloat16 autocast on a CPU without native bfloat16 (AVX-512 BF16 or AMX): training "
                          "steps run about 14x slower than float32 there (measured on an AMD EPYC); pass "
                          "--set precision=float32 (or auto)", RuntimeWarning, stacklevel=2)
        self.channels = tuple(tuple(c) for c in channels)
        self.symmetry = plan(cfg.domain, cfg.symmetry, levels, cfg.variant)
        """The networks ``cfg.symmetry`` augments and their action maps (:func:`hsa_full.agents.symmetry.plan`)."""
        self.half_turn = place_plan(cfg.domain, cfg.place_symmetry, levels, cfg.variant)
        """The hand's half turn on the place networks, or None (:func:`hsa_full.agents.symmetry.place_plan`)."""
        P = levels.image_px
        capacity = replay_capacity(cfg.max_experiences, cfg.train_every, tmax)
        self.nets, self.opts, self.replay = [], [], []
        for lv in range(levels.n_levels):
            nets = [self._network(lv, h, generator) for h in (GRASP, PLACE)]
            nets = [m.to(device, memory_format=torch.channels_last) for m in nets]
            self.nets.append(nets)
            self.opts.append([adam(m, cfg.lr, cfg.weight_decay) for m in nets])
            self.replay.append([Replay(capacity, cfg.max_experiences, len(self.channels[h]), P) for h in (GRASP, PLACE)])

    # ------------------------------------------------------------------ what the two kinds of agent differ in
    def _network(self, lv: int, h: int, generator: torch.Generator) -> torch.nn.Module:
        """Network ``h`` of level ``lv``."""
        raise NotImplementedError

    def _flat(self, y: torch.Tensor) -> torch.Tensor:
        """A network's output as ``(k, outputs)`` (standard) or ``(k,)`` (a critic's one value per image)."""
        raise NotImplementedError

    def decide(self, world, explore: np.ndarray, random_actions: np.ndarray, timers: Timers
               ) -> tuple[np.ndarray, np.ndarray]:
        """One level's actions for every scene of ``world`` and the observations they were chosen from.

        ``explore (B,)`` marks the scenes that take ``random_actions`` instead of the greedy cell.
        Returns ``actions (B,)`` and ``obs (B, 2, P, P)`` float32 (channel 1 is the hand-contents
        image; grasp networks use channel 0 only).
        """
        raise NotImplementedError

    def _stored_actions(self, actions: np.ndarray) -> np.ndarray:
        """What an experience records as its action (the output its target trains)."""
        raise NotImplementedError

    def _fitted(self, y: torch.Tensor, actions: np.ndarray) -> torch.Tensor:
        """The outputs ``(k,)`` a minibatch's targets regress, from the network's raw outputs ``y``."""
        raise NotImplementedError

    def _level_values(self, world, scene: int, lv: int, h: int, foci: np.ndarray, timers: Timers) -> np.ndarray:
        """``(len(foci), outputs)`` values of level ``lv`` at each focus of ``scene`` (top-n sampling)."""
        L = self.levels.L
        z = self.levels.levels[lv].z if lv < L else self.levels.orientations[lv - L].z
        return self.q_values(lv, h, self._focus_inputs(world, scene, foci, z, h))

    def observations(self, images: np.ndarray, rows: np.ndarray, h: int) -> np.ndarray:
        """The input of network ``h`` for ``rows``: ``images[rows]`` at that network's channels."""
        ch = self.channels[h]
        if ch == tuple(range(len(ch))):
            return images[rows, : len(ch)]
        return images[np.ix_(rows, ch)]

    # ------------------------------------------------------------------ acting
    def epsilons(self) -> np.ndarray:
        """``(L, 2)`` epsilon per network from its own list: its length (``cfg.eps_decay``) or, where
        ``cfg.eps_successes`` is set for that e.e. status, its count of positive targets."""
        m = np.array([d or self.cfg.max_experiences for d in self.cfg.eps_decay], np.float64)
        counts = np.array([[len(r) for r in lv] for lv in self.replay], np.float64)
        for h, s in enumerate(self.cfg.eps_successes):
            if s:
                m[h] = s
                counts[:, h] = [lv[h].n_positive() for lv in self.replay]
        return np.maximum(self.cfg.eps_min, 1.0 - counts / m)

    def _tensor(self, a: np.ndarray) -> torch.Tensor:
        """Images as a float32 NCHW tensor in channels-last memory (the fast layout for oneDNN and cuDNN)."""
        x = torch.from_numpy(np.ascontiguousarray(a)).to(self.device).float()
        return x.contiguous(memory_format=torch.channels_last)

    def _autocast(self):
        return torch.autocast(self.device.type, dtype=torch.bfloat16, enabled=self.cfg.precision == "bfloat16")

    @torch.inference_mode()
    def q_values(self, level: int, h: int, images: np.ndarray) -> np.ndarray:
        """Standard: ``(k, n^3)`` Q-values of ``images (k, 1 + h, P, P)``; lookahead: ``(k,)`` critic values."""
        net = self.nets[level][h]
        out = []
        for i in range(0, images.shape[0], CHUNK):
            with self._autocast():
                y = net(self._tensor(images[i:i + CHUNK]))
            out.append(self._flat(y))
        return torch.cat(out).float().cpu().numpy()

    # ------------------------------------------------------------------ experiences
    def store(self, level: int, hold: np.ndarray, obs: np.ndarray, actions: np.ndarray) -> list[np.ndarray]:
        """Append each scene's ``(obs, action)`` to its network's list; returns the slots per e.e. status."""
        slots = []
        for h in (GRASP, PLACE):
            rows = np.flatnonzero(hold == h)
            a = self._stored_actions(actions[rows])
            slots.append(self.replay[level][h].add(self.observations(obs, rows, h), a) if rows.size else rows)
        return slots

    def mark_turnable(self, stage: list[list[np.ndarray]], hold: np.ndarray, rotations: np.ndarray) -> None:
        """Flag the place experiences of one overt stage (``stage[level]``: :meth:`store`'s slots) that the half turn
        may move: those whose stage placed with a rotation that has a partner (``rotations (B,)``: the orientation
        level's actions).  Nothing to do without ``place_symmetry``."""
        if self.half_turn is None:
            return
        flags = self.half_turn.turnable[rotations[hold == PLACE]]
        for lv, slots in enumerate(stage):
            self.replay[lv][PLACE].set_turnable(slots[PLACE], flags)

    # ------------------------------------------------------------------ learning
    def train_round(self, rng: np.random.Generator, timers: Timers, workers: int = 1) -> np.ndarray:
        """Prune, shuffle and fit every network (level by level, grasp then place).

        ``workers`` networks are fitted at once, each on its own thread; the networks are independent and
        their orders are drawn from ``rng`` first, in the serial order, so the weights after the round do not
        depend on ``workers`` (with one torch thread per op: :func:`analysis.upright.train_realization`).
        Returns ``(L, 2, 3)``: per network the mean minibatch MSE, the L2 term after the round and
        the number of minibatches.

        Under ``cfg.symmetry`` each sample of an augmented network is used under a group element drawn from
        ``rng`` right after that network's order (nothing is drawn for the others, so ``symmetry=none`` draws
        what it always drew): its image channels and its action move together (:mod:`hsa_full.agents.symmetry`).
        Under ``cfg.place_symmetry`` each sample of a place network draws a coin after that (a half turn where it is
        heads and the experience is turnable: :func:`hsa_full.agents.symmetry.turn_hands`).  Under
        ``cfg.expert_margin`` the expert's samples with credit add the large-margin term (:meth:`_margin_loss`); it
        draws nothing, and the reported MSE then includes it.
        """
        out = np.zeros((self.levels.n_levels, 2, 3))
        bs, cap, margin = self.cfg.batch_size, self.cfg.steps_per_round, self.cfg.expert_margin
        group = self.symmetry.group
        jobs = []
        for lv in range(self.levels.n_levels):
            for h in (GRASP, PLACE):
                n = self.replay[lv][h].prune()
                if n == 0 or n < self.cfg.min_experiences:
                    continue
                order = self.replay[lv][h].slots(rng.permutation(n))
                batches = -(-n // bs)
                batches = min(batches, cap) if cap else batches
                maps = self.symmetry.maps[lv][h]
                elements = None if maps is None else rng.integers(len(group), size=min(n, batches * bs))
                turns = (rng.integers(2, size=min(n, batches * bs)).astype(bool)
                         if h == PLACE and self.half_turn is not None else None)
                jobs.append((lv, h, order, batches, maps, elements, turns))

        def fit(job) -> None:
            t0 = time.perf_counter()
            lv, h, order, batches, maps, elements, turns = job
            r, net, opt = self.replay[lv][h], self.nets[lv][h], self.opts[lv][h]
            total = 0.0
            for i in range(batches):
                s = order[i * bs:(i + 1) * bs]
                g = torch.from_numpy(r.targets[s]).to(self.device)
                x, a = self._tensor(r.images[s]), r.actions[s]
                if maps is not None:
                    e = elements[i * bs:(i + 1) * bs]
                    x, a = transform_images(x, e, group), maps[e, a]
                if turns is not None:
                    x, a = turn_hands(x, a, turns[i * bs:(i + 1) * bs] & r.turnable[s], self.half_turn,
                                      orientation=lv >= self.levels.L)
                with self._autocast():
                    y = net(x)
                loss = torch.mean((self._fitted(y, a) - g) ** 2)
                if margin:
                    loss = loss + self._margin_loss(y, a, r.expert[s] & (r.targets[s] > 0), margin)
                opt.zero_grad(set_to_none=True)
                loss.backward()
                opt.step()
                total += loss.item()
            out[lv, h] = total / batches, l2_penalty(net, self.cfg.weight_decay), batches
            timers.add(f"train_l{lv + 1}_{'grasp' if h == GRASP else 'place'}", t0)

        if workers > 1 and len(jobs) > 1:
            jobs.sort(key=lambda j: -j[3])   # the longest first: the threads finish together
            with ThreadPoolExecutor(min(workers, len(jobs))) as pool:
                list(pool.map(fit, jobs))
        else:
            for job in jobs:
                fit(job)
        return out

    def _margin_loss(self, y: torch.Tensor, actions: np.ndarray, expert: np.ndarray, margin: float) -> torch.Tensor:
        """DQfD's large-margin term (``cfg.expert_margin``): the sum over the minibatch's rows marked ``expert`` of
        ``max_a [Q(s, a) + margin (a != a_E)] - Q(s, a_E)``, divided by the minibatch size so that each such sample
        weighs as much as its squared error; zero where no row is marked.  ``y``: the network's raw outputs,
        ``actions``: the stored (expert's) actions."""
        rows = np.flatnonzero(expert)
        if not rows.size:
            return y.new_zeros((), dtype=torch.float32)
        q = self._flat(y)[torch.from_numpy(rows).to(self.device)].float()
        a = torch.from_numpy(actions[rows]).to(self.device)[:, None]
        qa = q.gather(1, a)
        lifted = (q + margin).scatter(1, a, qa)   # the expert's own action gets no margin
        return (lifted.max(dim=1).values - qa[:, 0]).sum() / y.shape[0]

    # ------------------------------------------------------------------ top-n sampling
    def _focus_inputs(self, world, scene: int, foci: np.ndarray, z, h: int) -> np.ndarray:
        """Network ``h``'s inputs ``(k, len(channels[h]), P, P)`` for crops ``z`` of ``scene`` at ``foci (k, 3)``.

        Channel 0 is the crop rendered at each focus; any other channel is copied from the scene's
        ``world.images`` (the hand-contents image, the time plane), as :meth:`observations` selects them.
        """
        ch = self.channels[h]
        imgs = world.render(np.full(foci.shape[0], scene, np.int64), foci, z)
        x = np.empty((foci.shape[0], len(ch)) + imgs.shape[1:], np.float32)
        for i, c in enumerate(ch):
            x[:, i] = imgs if c == 0 else world.images[scene, c]
        return x

    @torch.inference_mode()
    def top_n(self, world, scene: int, n: int, rank: str = "p") -> list[tuple]:
        """The ``n`` best e.e. poses of ``scene``'s current overt stage, best first.

        ``p_0 = 1`` and ``p_l = p_{l-1} clip((Q_l - Q_min) / (Q_max - Q_min), 0, 1)`` with
        :data:`Q_RANGE` (grasp Q in [-1, 1], place Q in [0, 1]).  Level 1 evaluates one image at
        ``T_s^1``; each later level evaluates the kept foci as one batch (a crop at each focus, plus
        the scene's other channels of ``world.images`` where the network sees them) and keeps ``n``
        (parent, child) pairs: the ``n`` best by ``p_l`` for ``rank="p"`` (the paper), the ``n`` best by
        the level's raw ``Q_l`` for ``rank="q"`` (the authors' code; its list is then ordered by ``Q_L``,
        not by ``p_L``).  Orientation levels (bottles: 60 grasp angles or 3 place rotations) follow
        the position levels; their crop ``z`` is centred on the e.e. position.

        Returns, best first by the ranking:

        * upright pegs (position levels only): ``[(position (3,), p_L, action indices), ...]``;
        * with an orientation level (bottles): ``[(position (3,), orientation index, p_L, action
          indices), ...]``, the orientation index (an index of ``world.angles`` for a grasp, of
          ``PLACE_ROTATIONS`` for a place) being the last action index.

        ``position`` is ``levels.leaf_position`` of the position-level indices.  Fewer than ``n``
        entries come back only when a stage has fewer than ``n`` leaves.

        >>> from hsa_full.agents.config import preset
        >>> from hsa_full.agents.train import Trainer
        >>> tr = Trainer(preset("tiny"), 0); tr.world.reset(np.random.default_rng(0))
        >>> top = tr.agent.top_n(tr.world, scene=0, n=3)
        >>> len(top), len(top[0][2]), top[0][1] >= top[1][1] >= top[2][1]
        (3, 3, True)
        """
        if n < 1:
            raise ValueError(f"n must be >= 1, got {n}")
        if rank not in ("p", "q"):
            raise ValueError(f"rank must be 'p' (the paper's p_l) or 'q' (raw Q_l, the authors' code), got {rank!r}")
        L, n_orient = self.levels.L, len(self.levels.orientations)
        if n_orient > 1:
            raise ValueError(f"top-n sampling handles at most one orientation level, got {n_orient}")
        h = int(world.holding[scene])
        q_min, q_max = Q_RANGE[h]
        foci = np.array([world.centre], np.float64)
        p = np.ones(1)
        orient = None
        paths: list[tuple[int, ...]] = [()]
        timers = Timers()
        for lv in range(self.levels.n_levels):
            q = self._level_values(world, scene, lv, h, foci, timers)
            score = p[:, None] * np.clip((q - q_min) / (q_max - q_min), 0.0, 1.0)
            flat = np.argsort(-(score if rank == "p" else q), axis=None, kind="stable")[:n]
            parent, child = np.unravel_index(flat, score.shape)
            p = score.reshape(-1)[flat]
            if lv < L:
                foci = foci[parent] + self.levels.offsets(lv)[child]
            else:
                foci, orient = foci[parent], child
            paths = [paths[a] + (int(c),) for a, c in zip(parent, child)]
        if orient is None:
            return [(foci[i], float(p[i]), paths[i]) for i in range(foci.shape[0])]
        return [(foci[i], int(orient[i]), float(p[i]), paths[i]) for i in range(foci.shape[0])]

    # ------------------------------------------------------------------ checkpoints
    def state(self) -> dict[str, np.ndarray]:
        """Weights, Adam moments and experience lists as named numpy arrays (exact copies)."""
        out: dict[str, np.ndarray] = {}
        for lv in range(self.levels.n_levels):
            for h in (GRASP, PLACE):
                key = f"l{lv}h{h}"
                for name, t in self.nets[lv][h].state_dict().items():
                    out[f"net/{key}/{name}"] = t.detach().cpu().numpy()
                for i, st in self.opts[lv][h].state_dict()["state"].items():
                    for name, t in st.items():
                        out[f"opt/{key}/{i}/{name}"] = t.detach().cpu().numpy()
                for name, a in self.replay[lv][h].state().items():
                    out[f"replay/{key}/{name}"] = a
        return out

    def load_weights(self, state) -> None:
        """Network weights only (the ``net/...`` arrays of :meth:`state`, ``weights.npz`` or a checkpoint)."""
        for lv in range(self.levels.n_levels):
            for h in (GRASP, PLACE):
                net, key = self.nets[lv][h], f"l{lv}h{h}"
                net.load_state_dict({name: torch.from_numpy(np.array(state[f"net/{key}/{name}"]))
                                     for name in net.state_dict()})

    def load(self, state: dict[str, np.ndarray]) -> None:
        self.load_weights(state)
        for lv in range(self.levels.n_levels):
            for h in (GRASP, PLACE):
                key = f"l{lv}h{h}"
                opt = self.opts[lv][h]
                sd = opt.state_dict()
                prefix = f"opt/{key}/"
                st: dict = {}
                for k, a in state.items():
                    if k.startswith(prefix):
                        i, name = k[len(prefix):].split("/")
                        st.setdefault(int(i), {})[name] = torch.from_numpy(np.array(a))
                sd["state"] = st
                opt.load_state_dict(sd)
                self.replay[lv][h].load({name: state[f"replay/{key}/{name}"]
                                         for name in ("images", "actions", "targets", "turnable", "expert")
                                         if f"replay/{key}/{name}" in state})


class StandardAgent(Agent):
    """Standard HSA: each level's Q-map CNN scores all its cells from the one sense image at the focus."""

    def _network(self, lv, h, generator):
        cfg, levels, cin = self.cfg, self.levels, len(self.channels[h])
        if cfg.network == "equivariant" and lv < levels.L:   # position levels; orientation levels keep the paper's
            from .equivariant import equivariant_network   # imports e2cnn: only when asked for
            return equivariant_network(cfg.domain, cin, levels.levels[lv].samples, levels.image_px, cfg.width,
                                       generator, cfg.head_kernel[h])
        if cfg.domain != "upright":   # bottles and 6-DoF: the bottles CNN, any input channels, conv or dense head
            samples = levels.levels[lv].samples if lv < levels.L else 0
            return bottles_network(cin, levels.n_actions(lv, bool(h)), samples, levels.image_px, cfg.width, generator,
                                   cfg.head_kernel[h])
        return q_network(cin, levels.levels[lv].samples, levels.image_px, cfg.width, generator)

    def _flat(self, y):
        return y.reshape(y.shape[0], -1)

    def decide(self, world, explore, random_actions, timers):
        """Greedy scenes take the first maximum of their Q-map over ``world.images`` (rendered by
        ``world.observe``); see :meth:`Agent.decide`."""
        level = int(world.level[0])
        hold = world.holding.astype(np.int64)
        actions = random_actions.astype(np.int64, copy=True)
        mask = world.action_mask()
        t0 = time.perf_counter()
        for h in (GRASP, PLACE):
            rows = np.flatnonzero(~explore & (hold == h))
            if rows.size:
                q = self.q_values(level, h, self.observations(world.images, rows, h))
                if mask is not None:
                    q = np.where(mask[rows], q.reshape(rows.size, -1), -np.inf)
                actions[rows] = q.argmax(axis=1)
        timers.add("act", t0)
        return actions, world.images

    def _stored_actions(self, actions):
        return actions

    def _fitted(self, y, actions):
        return y.reshape(y.shape[0], -1).gather(1, torch.from_numpy(actions).to(self.device)[:, None]).reshape(-1)


class LookaheadAgent(Agent):
    """Lookahead HSA and Deictic Image Mapping (one level): a scalar critic per level and e.e. status scores
    the image of every candidate cell, in chunks of :data:`CHUNK` images."""

    renders_own_images = True

    def _network(self, lv, h, generator):
        return critic(len(self.channels[h]), self.levels.image_px, self.cfg.width, generator)

    def _flat(self, y):
        return y.reshape(y.shape[0], -1).squeeze(1)

    def _stored_actions(self, actions):
        return np.full(actions.size, -1, np.int64)   # the observation is the chosen candidate's image

    def _fitted(self, y, actions):
        return y.reshape(-1)

    def _level_values(self, world, scene, lv, h, foci, timers):
        if lv >= self.levels.L:
            return super()._level_values(world, scene, lv, h, foci, timers)
        values, _ = self._score_candidates(world, np.full(foci.shape[0], scene, np.int64), lv, h, timers, foci=foci)
        return values

    def candidate_images(self, world, rows: np.ndarray, level: int, foci: np.ndarray | None = None) -> np.ndarray:
        """``(len(rows), n^3, P, P)`` height maps of every candidate crop of ``level`` around each row's focus."""
        off = self.levels.offsets(level)
        foci = world.focus[rows] if foci is None else foci
        centres = (foci[:, None, :] + off[None, :, :]).reshape(-1, 3)
        imgs = world.render(np.repeat(rows, off.shape[0]), centres, self.levels.levels[level].z)
        return imgs.reshape(rows.size, off.shape[0], *imgs.shape[1:])

    def _score_candidates(self, world, rows: np.ndarray, level: int, h: int, timers: Timers,
                          foci: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Critic values ``(k, n^3)`` of every candidate of ``rows`` and their images, chunked over candidates."""
        off = self.levels.offsets(level)
        n, P = off.shape[0], self.levels.image_px
        foci = world.focus[rows] if foci is None else foci
        values = np.empty((rows.size, n), np.float32)
        keep = np.empty((rows.size, n, P, P), np.float32) if rows.size * n <= KEEP else None
        per = max(1, CHUNK // n)
        x = np.empty((min(CHUNK, rows.size * n), 1 + h, P, P), np.float32)
        for i0 in range(0, rows.size, per):
            rs = rows[i0:i0 + per]
            for c0 in range(0, n, CHUNK):
                c1 = min(n, c0 + CHUNK)
                k = rs.size * (c1 - c0)
                t0 = time.perf_counter()
                centres = (foci[i0:i0 + rs.size, None, :] + off[None, c0:c1, :]).reshape(-1, 3)
                xs = x[:k]
                xs[:, 0] = world.render(np.repeat(rs, c1 - c0), centres, self.levels.levels[level].z)
                if h == PLACE:
                    xs[:, 1] = np.repeat(world.images[rs, 1], c1 - c0, axis=0)
                t0 = timers.add("sense", t0)
                values[i0:i0 + rs.size, c0:c1] = self.q_values(level, h, xs).reshape(rs.size, c1 - c0)
                timers.add("act", t0)
                if keep is not None:
                    keep[i0:i0 + rs.size, c0:c1] = xs[:, 0].reshape(rs.size, c1 - c0, P, P)
        return values, keep

    def decide(self, world, explore, random_actions, timers):
        """Each greedy scene takes the candidate whose crop the critic values most; see :meth:`Agent.decide`.

        The critic scores candidate crops it renders itself; the observation is the chosen crop.
        """
        level = int(world.level[0])
        hold = world.holding.astype(np.int64)
        actions = random_actions.astype(np.int64, copy=True)
        P = self.levels.image_px
        obs = np.empty((world.n_scenes, 2, P, P), np.float32)
        obs[:, 1] = world.images[:, 1]
        chosen = np.zeros(world.n_scenes, bool)
        for h in (GRASP, PLACE):
            rows = np.flatnonzero(~explore & (hold == h))
            if not rows.size:
                continue
            values, imgs = self._score_candidates(world, rows, level, h, timers)
            actions[rows] = values.argmax(axis=1)
            if imgs is not None:
                obs[rows, 0] = imgs[np.arange(rows.size), actions[rows]]
                chosen[rows] = True
        rest = np.flatnonzero(~chosen)
        if rest.size:  # explorers, and greedy rows of grids too large to keep every image
            t0 = time.perf_counter()
            centres = world.focus[rest] + self.levels.offsets(level)[actions[rest] % self.levels.n_cells(level)]
            obs[rest, 0] = world.render(rest, centres, self.levels.levels[level].z)
            timers.add("sense", t0)
        return actions, obs
