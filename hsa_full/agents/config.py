"""The training protocol of one realization (frozen) and its presets ``paper``, ``cpu`` and ``tiny``.

``paper`` is the authors' published protocol (docs/upright.md, Training protocol): 80,000 episodes,
greedy from episode 75,000, a round every 1,000 episodes of one full epoch of minibatches of 64
over each network's FIFO list of at most 50,000 experiences, Adam at 1e-4, L2 1e-4 (1.5e-4 for the
lookahead critics), epsilon_min 0.04, one scene at a time.  ``cpu`` is the budgeted protocol for
two CPU cores; every field it changes, and why, is listed in :data:`CPU_CHANGES`.

>>> c = preset("cpu", levels="L12")
>>> c.levels, c.variant, c.rounds
('L12', 'standard', 120)
>>> preset("gpu")
Traceback (most recent call last):
...
ValueError: unknown preset 'gpu'; choose one of paper, cpu, tiny
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from ..core.levels import PRESETS as LEVEL_PRESET_NAMES
from ..core.levels import VARIANTS, HSALevels, level_preset, presets_of
DOMAINS = ("upright", "bottles", "sixdof")
"""``upright``: upright pegs on disks (:class:`hsa_full.upright.world.Batch`); ``bottles``: bottles on coasters
(:class:`hsa_full.bottles.world.BottlesBatch`); ``sixdof``: 6-DoF pick-place
(:class:`hsa_full.sixdof.world.SixdofBatch`)."""
PRECISIONS = ("float32", "bfloat16", "auto")
"""``auto`` is resolved to one of the other two before a run starts or records anything
(:func:`hsa_full.agents.agent.resolve_precision`)."""
WORLDS = ("default", "original")
NETWORKS = ("paper", "equivariant")
"""Q-map networks of the position levels: the paper's CNNs, or C4-equivariant steerable CNNs
(:mod:`hsa_full.agents.equivariant`; orientation levels keep the paper's networks either way)."""
EXPERT_DOMAINS = ("upright", "bottles", "sixdof")
"""Domains with a scripted expert (``hsa_full.<domain>.expert``) that can seed the lists (``expert_episodes``); it
acts through the agent's own exploration path, so every variant stores its experiences as its own."""


@dataclass(frozen=True)
class TrainConfig:
    """One realization's agent and protocol (defaults: the published protocol, standard L = 3)."""

    domain: str = "upright"
    """The world: ``upright`` (pegs on disks), ``bottles`` (bottles on coasters) or ``sixdof`` (6-DoF pick-place)."""
    variant: str = "standard"
    """``standard``: a Q-map CNN per level and e.e. status; ``lookahead``: a scalar critic scoring candidate images;
    ``deictic``: that critic over one level of candidates (Deictic Image Mapping)."""
    levels: str = "L123"
    """HSA level preset, a name in the table ``hsa_full.core.levels.LEVEL_PRESETS``."""
    grid: tuple[int, ...] = ()
    """Samples per axis, one per level, replacing the preset's (empty keeps them); e.g. 16 for deictic."""
    image_px: int = 64
    """Pixels per sense-image side (the paper: 64)."""
    world: str = "default"
    """World rules: ``default`` (hsa_full.upright.config.WorldConfig) or ``original`` (the authors' geometry quirks)."""
    world_settings: tuple[str, ...] = ()
    """World fields changed by ``FIELD=VALUE`` strings (:meth:`hsa_full.upright.config.WorldConfig.with_settings`)."""
    n_episodes: int = 80_000
    """Episodes per realization (original ``nEpisodes``)."""
    greedy_from: int = 75_000
    """Episodes from this index on act greedily, epsilon = 0 (original ``unbiasOnEpisode``); training goes on."""
    train_every: int = 1_000
    """A training round follows every ``train_every`` episodes (original ``trainEvery``)."""
    max_experiences: int = 50_000
    """FIFO length of each network's experience list, pruned at each round (original ``maxExperiences``)."""
    batch_size: int = 64
    """Minibatch size."""
    steps_per_round: int = 0
    """Minibatches per network per round; 0 = one full epoch over its list (the original)."""
    lr: float = 1e-4
    """Adam learning rate (betas 0.9, 0.999; eps 1e-7, the Keras default)."""
    weight_decay: float = 1e-4
    """Keras ``l2(lambda)`` on conv kernels: ``lambda * sum(w^2)`` added to the loss (biases exempt)."""
    eps_min: float = 0.04
    """Floor of each network's epsilon = max(eps_min, 1 - |own list| / max_experiences)."""
    eps_decay: tuple[int, int] = (0, 0)
    """List lengths (grasp, place networks) at which epsilon reaches eps_min, in place of max_experiences:
    epsilon = max(eps_min, 1 - |own list| / n); 0 = max_experiences (the authors' rule).  A place list grows only
    with the grasps that held, so on a short budget it may never fill (6-DoF: docs/sixdof.md)."""
    eps_successes: tuple[int, int] = (0, 0)
    """Successes (experiences with a positive target) in a network's own list at which its epsilon reaches eps_min:
    epsilon = max(eps_min, 1 - successes / n), replacing the list-length rule for that network; 0 = off.  A place
    network then explores at random until a place has succeeded (bottles trials: docs/bottles.md)."""
    width: float = 1.0
    """Multiplier of the paper's channel counts (32, 64, 32, 32); 1 = the paper's network."""
    head_kernel: tuple[int, int] = (2, 2)
    """Kernel of the conv head of the bottles and 6-DoF position networks (grasp, place); 2 = the paper's. 11 on the
    6 x 6 map lets each output cell see the whole image (``hsa_full.agents.nets.bottles_network``)."""
    precision: str = "float32"
    """``float32``, ``bfloat16`` (convolutions under bfloat16 autocast; weights, Adam state, the output layer and the
    loss stay float32) or ``auto``: bfloat16 where the device runs it natively (a CPU with AVX-512 BF16 or AMX, a
    GPU with bfloat16), float32 elsewhere; records hold the resolved value, never ``auto``."""
    n_scenes: int = 1
    """Scenes acted in lockstep (one network call per level for all of them); epsilon is refreshed per batch."""
    checkpoint_every: int = 5
    """Rounds between checkpoints (weights, Adam, replay, generator states, records); ~4 GB with full 50k lists."""
    min_experiences: int = 0
    """A network with fewer experiences than this skips its training round (bottles: the authors' 2,000)."""
    network: str = "paper"
    """Q-map network of the position levels: ``paper`` (the paper's CNN of the domain) or ``equivariant`` (a
    C4-equivariant steerable CNN, exactly equivariant under 90-degree turns: :mod:`hsa_full.agents.equivariant`)."""
    expert_episodes: int = 0
    """Episodes of the domain's scripted expert whose experiences fill the lists before learning (DQfD-style; not
    the paper's protocol, so such runs form their own variant); 0 = none, the paper's."""
    expert_margin: float = 0.0
    """Large-margin loss on the expert's experiences that earned credit (DQfD, Hester et al. 2018): each such sample
    of a minibatch adds ``max_a [Q(s, a) + m (a != a_E)] - Q(s, a_E)`` to its squared error, with ``m`` this margin
    and ``a_E`` the expert's action, so that the expert's cell is pushed above every other by ``m``, not only
    towards its target; 0 = off (plain regression of every experience, the paper's loss).  Needs
    ``expert_episodes`` and standard HSA (a Q-map holds the other actions; a lookahead critic scores one image)."""
    symmetry: str = "none"
    """Exact symmetry augmentation (docs/symmetry.md): each minibatch sample of a training round is used under a
    random element of this group, acting on its images and its action: ``none`` (the paper's), ``d2`` (flips of x
    and y), ``c4`` (quarter turns) or ``d4`` (both); refused where the domain's rules break the group
    (:func:`hsa_full.agents.symmetry.plan`)."""
    place_symmetry: str = "none"
    """Exact augmentation of the bottles place networks (docs/symmetry.md, the hand's half turn): ``none`` (the
    paper's) or ``half_turn``: each minibatch sample of a place network whose stage placed with rotation 0 or 2 is
    used, with probability 1/2, with its hand-contents image turned 180 degrees and (at the orientation level) the
    other of the two rotations, a half turn of the hand apart; top-down places are never moved.  Bottles only;
    independent of ``symmetry``, which acts on the grasp networks (:func:`hsa_full.agents.symmetry.place_plan`)."""

    def __post_init__(self) -> None:
        if self.domain not in DOMAINS:
            raise ValueError(f"domain must be one of {', '.join(DOMAINS)}, got {self.domain!r}")
        if self.variant not in VARIANTS:
            raise ValueError(f"variant must be one of {', '.join(VARIANTS)}, got {self.variant!r}")
        if self.levels not in LEVEL_PRESET_NAMES:
            raise ValueError(f"unknown HSA level preset {self.levels!r}; choose one of {', '.join(LEVEL_PRESET_NAMES)}")
        allowed = presets_of(self.domain)
        if self.levels not in allowed:
            raise ValueError(f"level preset {self.levels!r} is not one of the {self.domain} domain's: {', '.join(allowed)}")
        if self.domain != "upright" and self.variant != "standard":
            raise ValueError(f"the {self.domain} domain runs standard HSA only (variant standard)")
        if self.precision not in PRECISIONS:
            raise ValueError(f"precision must be one of {', '.join(PRECISIONS)}, got {self.precision!r}")
        if self.world not in WORLDS:
            raise ValueError(f"world must be one of {', '.join(WORLDS)}, got {self.world!r}")
        if self.network not in NETWORKS:
            raise ValueError(f"network must be one of {', '.join(NETWORKS)}, got {self.network!r}")
        if self.network == "equivariant" and self.variant != "standard":
            raise ValueError(f"network=equivariant replaces standard HSA's Q-map networks; the {self.variant} "
                             f"variant scores candidate images with a critic")
        object.__setattr__(self, "grid", tuple(self.grid))
        object.__setattr__(self, "world_settings", tuple(self.world_settings))
        for name, lo, zero in (("eps_decay", 0, "; 0 = max_experiences"), ("eps_successes", 0, "; 0 = off"),
                               ("head_kernel", 1, "")):
            pair = tuple(getattr(self, name))
            if len(pair) != 2 or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and v >= lo
                                         and float(v).is_integer() for v in pair):
                raise ValueError(f"{name} must be two integers >= {lo} (grasp, place{zero}), got {getattr(self, name)!r}")
            object.__setattr__(self, name, tuple(int(v) for v in pair))
        if self.domain == "upright" and self.head_kernel != (2, 2):
            raise ValueError("head_kernel applies to the bottles and sixdof networks; upright pegs has the paper's 7x7 head")
        for name in ("n_episodes", "train_every", "max_experiences", "batch_size", "n_scenes", "checkpoint_every",
                     "image_px"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
        for name in ("steps_per_round", "greedy_from", "min_experiences", "expert_episodes"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 0:
                raise ValueError(f"{name} must be an integer >= 0, got {v!r}")
        for name, lo in (("lr", 0.0), ("width", 0.0)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > lo):
                raise ValueError(f"{name} must be a positive number, got {v!r}")
        if not (math.isfinite(self.weight_decay) and self.weight_decay >= 0):
            raise ValueError(f"weight_decay must be >= 0, got {self.weight_decay!r}")
        if not (0.0 <= self.eps_min <= 1.0):
            raise ValueError(f"eps_min must lie in [0, 1], got {self.eps_min!r}")
        for name in ("train_every", "greedy_from", "n_episodes"):
            if getattr(self, name) % self.n_scenes:
                raise ValueError(f"{name} = {getattr(self, name)} must be a multiple of n_scenes = {self.n_scenes}")
        if self.expert_episodes and self.domain not in EXPERT_DOMAINS:
            raise ValueError(f"expert_episodes needs a scripted expert; the {self.domain} domain has none")
        if not (isinstance(self.expert_margin, (int, float)) and not isinstance(self.expert_margin, bool)
                and math.isfinite(self.expert_margin) and self.expert_margin >= 0):
            raise ValueError(f"expert_margin must be a number >= 0, got {self.expert_margin!r}")
        if self.expert_margin and not self.expert_episodes:
            raise ValueError("expert_margin needs expert_episodes > 0: the margin acts on the expert's experiences")
        if self.expert_margin and self.variant != "standard":
            raise ValueError(f"expert_margin needs standard HSA's Q-maps; the {self.variant} variant's critic scores "
                             f"one image, with no other actions to push below the expert's")
        if self.greedy_from > self.n_episodes:
            raise ValueError(f"greedy_from = {self.greedy_from} lies beyond n_episodes = {self.n_episodes}")
        self.world_config()  # raises on a bad world setting
        lv = self.hsa_levels()  # raises on a grid that does not match the levels
        if self.symmetry != "none":
            from .symmetry import plan
            plan(self.domain, self.symmetry, lv, self.variant)   # raises on a group the domain's rules break
        if self.place_symmetry != "none":
            from .symmetry import place_plan
            place_plan(self.domain, self.place_symmetry, lv, self.variant)   # raises outside bottles
        for i, level in enumerate(lv.levels):
            if self.network == "equivariant":
                if level.z[0] != level.z[1] or level.d[0] != level.d[1]:
                    raise ValueError(f"level {i + 1}: network=equivariant needs a crop and cells square in x and y "
                                     f"(its Q-map must turn onto itself), got z {level.z[:2]}, d {level.d[:2]}")
                equivariant_pools(lv.image_px, level.samples, EQUIVARIANT_POOL_SLOTS[self.domain], i)
                continue
            if self.domain != "upright":
                continue   # the bottles network has a conv head where the grid fits its map, else a dense one
            if self.variant == "standard":
                q_map_halvings(lv.image_px, level.samples, i)
            elif lv.image_px % 32:
                raise ValueError(f"the lookahead critic needs images of a multiple of 32 pixels, got {lv.image_px}")

    # ------------------------------------------------------------------ derived
    @property
    def rounds(self) -> int:
        """Training rounds in a realization."""
        return self.n_episodes // self.train_every

    def hsa_levels(self) -> HSALevels:
        """The level list the agent acts on (the preset, its grid replaced, the variant set)."""
        lv = level_preset(self.levels, image_px=self.image_px)
        if self.grid:
            if len(self.grid) != lv.L:
                raise ValueError(f"grid has {len(self.grid)} entries for the {lv.L} levels of preset {self.levels}")
            if any(not isinstance(n, int) or isinstance(n, bool) or n < 1 for n in self.grid):
                raise ValueError(f"grid entries must be integers >= 1, got {list(self.grid)}")
            lv = dataclasses.replace(lv, levels=tuple(dataclasses.replace(x, samples=n)
                                                      for x, n in zip(lv.levels, self.grid)))
        if lv.variant != self.variant:
            lv = dataclasses.replace(lv, variant=self.variant)
        return lv

    def world_config(self):
        """The domain's world config (``WorldConfig`` or ``BottlesConfig``) with ``world_settings`` applied."""
        if self.domain == "bottles":
            from ..bottles.config import BottlesConfig as W
        elif self.domain == "sixdof":
            from ..sixdof.config import SixdofConfig as W
        else:
            from ..upright.config import WorldConfig as W
        base = W.original() if self.world == "original" else W()
        return base.with_settings(self.world_settings)

    def world_class(self) -> type:
        """The domain's batch class (``Batch``, ``BottlesBatch`` or ``SixdofBatch``)."""
        if self.domain == "bottles":
            from ..bottles.world import BottlesBatch as B
        elif self.domain == "sixdof":
            from ..sixdof.world import SixdofBatch as B
        else:
            from ..upright.world import Batch as B
        return B

    def make_world(self, n_scenes: int | None = None):
        """A batch of ``n_scenes`` (default the config's) scenes of the domain (the trainer's world)."""
        return self.world_class()(self.n_scenes if n_scenes is None else n_scenes, self.hsa_levels(),
                                  self.world_config())

    def expert(self, world):
        """The domain's scripted expert on ``world``: a callable giving one action per scene for its current
        decision (reading the true scene)."""
        if self.domain == "bottles":
            from ..bottles.expert import Expert
            return Expert(world).actions
        if self.domain == "sixdof":
            from ..sixdof.expert import Expert
            return Expert(world).actions
        from ..upright.expert import expert_actions
        return lambda: expert_actions(world)

    def to_dict(self) -> dict:
        """The fields as JSON-ready values; ``expert_episodes``, ``expert_margin``, ``network``, ``symmetry`` and
        ``place_symmetry`` only where not the default, so that records of the paper's protocol stay as they were
        written before these fields existed."""
        d = dataclasses.asdict(self)
        if not self.expert_episodes:
            del d["expert_episodes"]
        if not self.expert_margin:
            del d["expert_margin"]
        if self.network == "paper":
            del d["network"]
        if self.symmetry == "none":
            del d["symmetry"]
        if self.place_symmetry == "none":
            del d["place_symmetry"]
        d["grid"] = list(self.grid)
        d["world_settings"] = list(self.world_settings)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "TrainConfig":
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = set(d) - names
        if unknown:
            raise ValueError(f"unknown config fields: {', '.join(sorted(unknown))}")
        return cls(**{**d, "grid": tuple(d.get("grid", ())), "world_settings": tuple(d.get("world_settings", ()))})


def q_map_halvings(image_px: int, samples: int, level: int = 0) -> int:
    """Stride-2 layers (of the four before the last) that turn the image into the level's ``samples^2`` map.

    The Q-map CNN's output is ``samples x samples`` spatially with ``samples`` channels (z), so
    ``image_px / samples`` must be 1, 2, 4, 8 or 16; anything else is a levels/outputs mismatch.

    >>> q_map_halvings(64, 4), q_map_halvings(64, 16), q_map_halvings(64, 64)
    (4, 2, 0)
    """
    ratio = image_px / samples
    k = round(math.log2(ratio)) if ratio >= 1 else -1
    if not (0 <= k <= 4 and 2**k * samples == image_px):
        raise ValueError(f"level {level + 1}: {samples} samples per axis do not match the Q-map CNN's outputs; "
                         f"with {image_px}-pixel images the output grid is one of "
                         f"{', '.join(str(image_px >> j) for j in range(5) if image_px >> j << j == image_px)}")
    return k


EQUIVARIANT_POOL_SLOTS = {"upright": 4, "bottles": 3, "sixdof": 3}
"""Hidden convolutions of each domain's equivariant network, each of which may be followed by a pooling."""


def equivariant_pools(image_px: int, samples: int, slots: int = 4, level: int = 0) -> tuple[int, ...]:
    """Pooling factors (one per hidden convolution, 1 = none) that take ``image_px`` pixels to a ``samples`` grid.

    Exact C4 equivariance needs the pooling windows to tile the map, so ``image_px / samples`` must be an integer;
    its prime factors, smallest first, become the poolings, the two smallest merged while there are more than
    ``slots``.

    >>> equivariant_pools(64, 4), equivariant_pools(60, 6, 3), equivariant_pools(64, 64)
    ((2, 2, 2, 2), (2, 5, 1), (1, 1, 1, 1))
    """
    if image_px % samples:
        raise ValueError(f"level {level + 1}: network=equivariant needs the image side ({image_px} px) to be a "
                         f"multiple of the grid ({samples} per axis), so that its poolings tile the map exactly")
    factors, r, p = [], image_px // samples, 2
    while r > 1:
        while r % p == 0:
            factors.append(p)
            r //= p
        p += 1
    while len(factors) > slots:
        factors = sorted([factors[0] * factors[1]] + factors[2:])
    return tuple(factors) + (1,) * (slots - len(factors))


PRESET_NAMES = ("paper", "cpu", "tiny")

CPU_CHANGES = {
    "n_episodes": "30,000 instead of 80,000: a 15,000-episode trial ended at a greedy return of 3.51",
    "greedy_from": "28,000: the last 2,000 episodes greedy (paper: 5,000); the reported number is the last 1,000",
    "train_every": "250 instead of 1,000: rounds 4x as often; in trials at lr 3e-4 the return under epsilon at "
                   "14,000 episodes was 3.41 vs 2.95 with 500, the greedy return at 15,000 3.79 vs 3.27",
    "max_experiences": "10,000 instead of 50,000: epsilon = 1 - |list| / max decays 5x sooner. With 5,000 the "
                       "grasp networks reached epsilon 0.04 by episode ~1,300 and one seed of three stalled "
                       "(greedy 3.39 at 30,000 episodes); with 10,000 the same seed ended at 3.87 (20,000: slower, stopped)",
    "steps_per_round": "79 minibatches of 64 per network per round (about half the 10,000-list) instead of a "
                       "full epoch: the gradient budget of a full epoch over 5,000, which fits the hour",
    "precision": "auto: bfloat16 autocast where the CPU has native bfloat16 (AVX-512 BF16 or AMX; float32 output "
                 "layer and Adam), float32 elsewhere. Training steps: 3-6x faster with AMX, 1.6-2x with AVX-512 BF16 "
                 "(an AMD EPYC, one thread); a CPU without either emulates bfloat16 ~14x slower",
    "n_scenes": "50 scenes acted in lockstep: one network call per level for all of them",
    "checkpoint_every": "10 rounds (2,500 episodes) instead of 5: a checkpoint holds up to ~0.8 GB of replay",
}
"""Every field in which the ``cpu`` preset differs from ``paper``, with the reason (README has the measurements).

The learning rate and L2 stay the paper's: at lr 3e-4 (greedy 3.79 vs 3.51 after 15,000 episodes on
one seed) Adam normalises the L2 gradient of a network whose data gradient is still tiny, every
kernel shrinks by about lr per step, and on another seed the level-1 grasp network lost all
dependence on its image by episode 1,500 and never recovered; lr 1e-4, or no L2, kept it alive.
"""


BOTTLES_PAPER = dict(domain="bottles", levels="bottles", image_px=48, n_episodes=200_000, greedy_from=190_000,
                     train_every=1_000, max_experiences=50_000, weight_decay=0.0, eps_min=0.03,
                     min_experiences=2_000)
"""The authors' bottles protocol (docs/bottles.md): 200,000 episodes, the last 10,000 greedy, a round of one
epoch every 1,000, lists of 50,000, Adam 1e-4 without weight decay, epsilon floor 0.03, networks with
fewer than 2,000 experiences skip a round."""

BOTTLES_CPU_CHANGES = {
    "n_episodes": "20,000 instead of 200,000: 1.1-1.2 h per realization on one core of a 2-core AMD EPYC without "
                  "AVX-512 BF16 / AMX (two realizations at once, one torch thread each, float32), inside the 2-hour "
                  "budget; the earlier 60,000-episode preset took 4.8 h there (paper_figs/data/bottles_trials/preset-60k)",
    "greedy_from": "19,000: the last 1,000 episodes greedy (5 %, as the paper's 10,000 of 200,000)",
    "train_every": "250 instead of 1,000: rounds 4x as often, as the upright cpu preset",
    "max_experiences": "25,000 instead of 50,000: a grasp network's epsilon = 1 - |list| / max reaches its floor "
                       "after ~6,000 episodes instead of ~12,500 (a random grasp succeeds about once in 400 tries)",
    "steps_per_round": "79 minibatches of 64 per network per round instead of a full epoch (upright cpu preset)",
    "min_experiences": "500 = train_every * tmax / 2, the authors' rule for their 2,000 at train_every 1,000",
    "lr": "3e-4 instead of 1e-4: over 60,000 episodes greedy 1.86 grasped / 0.87 placed against 1.73 / 0.85, and "
          "with eps_decay=(0, 1000) 0.452 placed per episode at 22,000-24,000 against 0.370 (one seed each)",
    "eps_successes": "(0, 2): a place network explores at random until one of its places has succeeded and reaches "
                     "eps_min at the second (the grasp networks keep the authors' rule). A place list grows only "
                     "with grasps that held, so under the authors' rule place epsilon was 0.88 at episode 10,000 "
                     "and 0.013 bottles per episode were placed at 22,000-24,000; eps_decay=(0, 1000) placed on one "
                     "seed and on none of two others in 7,500 episodes; this rule placed on all six realizations "
                     "(docs/bottles.md, Learning protocol)",
    "n_scenes": "50 scenes acted in lockstep: one network call per level for all of them",
    "checkpoint_every": "10 rounds (2,500 episodes) instead of 5",
    "precision": "auto instead of float32: bfloat16 autocast where the CPU has native bfloat16 (AVX-512 BF16 or AMX), "
                 "float32 elsewhere. On an AMD EPYC with AVX-512 BF16 (no AMX), one thread, a minibatch step of 64 "
                 "took 27-35 ms instead of 55-70 ms; a CPU without either emulates bfloat16 ~14x slower",
}
"""Every field in which the bottles ``cpu`` preset differs from the bottles ``paper`` preset, with the reason.

The episode budget was sized in float32 on a CPU without native bfloat16; ``precision=auto`` keeps float32 there."""


SIXDOF_PAPER = dict(domain="sixdof", levels="sixdof", image_px=60, n_episodes=400_000, greedy_from=390_000,
                    train_every=2_000, max_experiences=50_000, batch_size=32, steps_per_round=3_000, lr=2.5e-4,
                    weight_decay=5e-4, eps_min=0.05, min_experiences=1_024)
"""The earlier 6-DoF system's protocol (docs/sixdof.md, Agents): 200 rounds of 100 scenes x 20 episodes (blocks; 250
for mugs and bottles), the last 5 rounds greedy, lists of 50,000, 3,000 minibatches of 32 per round, base lr 2.5e-4
and weight decay 5e-4 (its SGD's; here Adam's), epsilon floor 0.05, networks with fewer than 1,024 experiences skip
a round."""

SIXDOF_CPU_CHANGES = {
    "n_episodes": "20,000 instead of 400,000: 1.4 h per realization on one core of this 2-core machine with the dense "
                  "level 1; 2.3 h with level 1 on points and eps_decay (blocks, one core, load 2-3), whose place "
                  "networks train at the full 79 minibatches from episode ~14,500",
    "greedy_from": "19,000: the last 1,000 episodes greedy (5 %, as the other cpu presets)",
    "train_every": "250 instead of 2,000: rounds 8x as often, as the other cpu presets",
    "max_experiences": "10,000 instead of 50,000: epsilon reaches its floor 5x sooner (upright cpu preset)",
    "steps_per_round": "79 minibatches per network per round instead of 3,000 (the other cpu presets)",
    "min_experiences": "125 = train_every / 2, the authors' rule scaled as for bottles",
    "n_scenes": "50 scenes acted in lockstep",
    "checkpoint_every": "10 rounds",
    "precision": "auto instead of float32: bfloat16 autocast where the CPU has native bfloat16 (AVX-512 BF16 or AMX), "
                 "float32 elsewhere. On an AMD EPYC with AVX-512 BF16 (no AMX), one thread, a minibatch step of 64 "
                 "took 63-79 ms instead of 108-136 ms; a CPU without either emulates bfloat16 ~14x slower",
    "eps_decay": "(0, 1000): place networks reach eps_min at 1,000 experiences, grasp networks at max_experiences as "
                 "the authors'. A place list grows only with grasps that held, so under the authors' rule place "
                 "epsilon was still >= 0.51 at episode 11,500 and almost no training place was greedy at all 6 "
                 "levels. Blocks, same seed: grasp records identical, places in training over episodes 10,000-15,000 "
                 "57 against 10, greedy held-out places 4 of 276 grasps at 20,000 against 1 of 210 at 15,000",
    "world_settings": "rewards=shaped (the earlier system's partial credit; with the paper's sparse rewards 2 grasps "
                      "held in the first 2,500 episodes, so no place network trained) and level1_on_points=true "
                      "(level 1 chooses among cells holding sensed points, as the earlier system's level 1 chose among "
                      "points: blocks grasped per episode 0.53 against 0.10 for the dense grid at 12,500 episodes, "
                      "greedy held-out grasp rate 0.32 against 0.06 after 20,000; docs/sixdof.md)",
}
"""Every field in which the 6-DoF ``cpu`` preset differs from its ``paper`` preset, with the reason (the trials
behind them: docs/sixdof.md)."""


_TINY = dict(n_episodes=40, greedy_from=32, train_every=8, max_experiences=64, steps_per_round=2, batch_size=16,
             width=0.25, n_scenes=4, checkpoint_every=1)
"""The ``tiny`` preset of every domain (seconds per realization, for the tests)."""
_PRESETS = {
    "upright": {"paper": {},
                "cpu": dict(n_episodes=30_000, greedy_from=28_000, train_every=250, max_experiences=10_000,
                            steps_per_round=79, precision="auto", n_scenes=50, checkpoint_every=10),
                "tiny": _TINY},
    "bottles": {"paper": BOTTLES_PAPER,
                "cpu": dict(n_episodes=20_000, greedy_from=19_000, train_every=250, max_experiences=25_000,
                            steps_per_round=79, min_experiences=500, lr=3e-4, eps_successes=(0, 2), n_scenes=50,
                            checkpoint_every=10, precision="auto"),
                "tiny": dict(_TINY, min_experiences=0, world_settings=("set_size=8",))},
    "sixdof": {"paper": SIXDOF_PAPER,
               "cpu": dict(n_episodes=20_000, greedy_from=19_000, train_every=250, max_experiences=10_000,
                           steps_per_round=79, min_experiences=125, n_scenes=50, checkpoint_every=10,
                           precision="auto", eps_decay=(0, 1000), world_settings=("rewards=shaped", "level1_on_points=true")),
               "tiny": dict(_TINY, min_experiences=0, world_settings=("set_size=12",))},
}
"""Each domain's presets as the fields they set over the dataclass defaults (``paper``) or over ``paper``."""


def preset(name: str, domain: str = "upright", **changes) -> TrainConfig:
    """A named protocol of a domain; ``changes`` replace fields (``levels``, ``variant``, ...).

    For ``variant="lookahead"`` the defaults follow the original's lookahead files: the
    ``lookahead`` level preset and L2 1.5e-4; ``variant="deictic"`` is the same critic over the
    ``deictic`` preset's one level.

    >>> preset("paper", variant="lookahead").weight_decay
    0.00015
    >>> preset("paper", domain="bottles").n_episodes, preset("cpu", domain="bottles").levels
    (200000, 'bottles')
    """
    if name not in PRESET_NAMES:
        raise ValueError(f"unknown preset {name!r}; choose one of {', '.join(PRESET_NAMES)}")
    if domain not in DOMAINS:
        raise ValueError(f"unknown domain {domain!r}; choose one of {', '.join(DOMAINS)}")
    base = dict(_PRESETS[domain]["paper"])
    if domain == "upright" and changes.get("variant") in ("lookahead", "deictic"):
        base.update(levels=changes["variant"], weight_decay=1.5e-4)
    if name != "paper":
        base.update(_PRESETS[domain][name])
    base.update(changes)
    return TrainConfig(**base)
