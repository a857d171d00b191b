"""One realization of HSA training on upright pegs on disks, as a resumable state machine.

:class:`Trainer` follows the paper's Algorithm 1 with the original's choices (docs/upright.md,
Training protocol):
episodes of ``tmax`` overt stages, ``L`` sense decisions each; every level's experience of a stage
gets the stage's reward as its Monte Carlo target (gamma = 0); a training round after every
``train_every`` episodes; epsilon per network from the size of its list, 0 from ``greedy_from`` on.
``n_scenes`` episodes run in lockstep (the batch refreshes epsilon once per ``n_scenes`` episodes;
the original refreshed it per episode, a difference of at most ``n_scenes * tmax`` list entries).

All randomness comes from one seed: ``SeedSequence(seed)`` spawns the scene stream, the
exploration stream, the shuffling stream, the weight initialisation and the scenes of any expert
episodes (``expert_episodes``: the domain's scripted expert fills the lists before learning,
:meth:`Trainer.seed_with_expert`).  :meth:`Trainer.state` captures everything (weights, Adam moments, experience lists, generator states, records) as numpy
arrays at a round boundary; :meth:`Trainer.load` continues from it bit for bit.

Records (per episode unless noted; the original's ``results-<seed>.mat`` fields, snake_case):
``episode_return``, ``episode_placed`` (pegs on disks at the end), ``episode_time`` (s, the
batch's time / ``n_scenes``), ``step_epsilon (N, tmax)`` (epsilon of the last level's network at
each stage), ``step_reward (N, tmax)`` (the reward of each overt stage), ``step_holding (N, tmax)``
(1 where the hand held a peg as the stage began, so the stage was a place; 0 for a grasp),
``database_size`` (all lists, before pruning), and per round ``loss (R, L, 2)``
(mean minibatch MSE, grasp and place), ``l2 (R, L, 2)``, ``batches (R, L, 2)``, ``round_time (R,)``.

>>> from hsa_full.agents.config import preset
>>> tr = Trainer(preset("tiny", n_episodes=8, greedy_from=8), seed=0)
>>> tr.run(); tr.episode, tr.round, tr.records["episode_return"].shape
(8, 1, (8,))
"""
from __future__ import annotations

import json
import time
from typing import Callable

import numpy as np
import torch

from .agent import GRASP, PLACE, Agent, Timers, make_agent, network_parameters, resolve_precision
from .config import TrainConfig
from .nets import resolve_device
from .replay import replay_capacity

SEED_STREAMS = ("scenes", "explore", "shuffle", "init", "expert")
"""The streams spawned from a realization's seed, in order (``expert``: the scenes of the expert's episodes; spawned
last, so that the others are those of runs made before it existed)."""
LATER_RECORDS = {"step_reward": np.nan, "step_holding": -1}
"""Records added after runs were checkpointed, and what marks their episodes from before a resume as unknown."""


def memory_needed(cfg: TrainConfig) -> tuple[float, str]:
    """Bytes one realization of ``cfg`` holds for the whole run, from the config alone (nothing allocated), and
    what they are: the experience lists at their ring capacity (float16 images, 14 bytes of action, target and
    flags per slot), the networks with their gradients and Adam moments (float32), the batch's world images and
    observations, one minibatch and the episode records.  A checkpoint adds one field of one list at a time (the ring
    is compacted in place and streamed to the file, :meth:`~hsa_full.agents.replay.Replay.state`).

    >>> from hsa_full.agents.config import preset
    >>> small, _ = memory_needed(preset("tiny", domain="bottles"))
    >>> big, what = memory_needed(preset("tiny", domain="bottles", image_px=1024))
    >>> small < 1e8 < 5e9 < big, what.split(",")[0]
    (True, 'experience lists 3.2 GB')
    """
    from hsa_theory.memory import human_bytes
    levels, world = cfg.hsa_levels(), cfg.world_class()
    P, L = levels.image_px, levels.n_levels
    cap = replay_capacity(cfg.max_experiences, cfg.train_every, cfg.world_config().tmax)
    inputs = [len(c) for c in world.channels]
    lists = L * sum(cap * (c * P * P * 2 + 14) for c in inputs)
    nets = 16.0 * network_parameters(cfg, levels, world.channels)
    planes = max(max(c) for c in world.channels) + 1
    images = 4.0 * P * P * (2 * cfg.n_scenes * planes + cfg.batch_size * max(inputs))
    records = 64.0 * cfg.n_episodes   # preallocated for the whole run: returns, epsilons, rewards, ... per episode
    return lists + nets + images + records, (f"experience lists {human_bytes(lists)}, networks {human_bytes(nets)}, "
                                             f"images {human_bytes(images)}, episode records {human_bytes(records)}")


class Trainer:
    """One realization: world, agent, generators and records (see the module doc)."""

    def __init__(self, cfg: TrainConfig, seed, device: str = "cpu", workers: int = 1):
        """``seed``: an int, a list of ints or a ``numpy.random.SeedSequence`` (the runner's); ``workers``: how
        many networks a training round fits at once (:meth:`~hsa_full.agents.agent.Agent.train_round`)."""
        self.device = resolve_device(device)
        self.cfg = cfg = resolve_precision(cfg, self.device)
        self.workers = int(workers)
        self.levels = cfg.hsa_levels()
        self.world = cfg.make_world()
        self.tmax = self.world.world.tmax
        root = (np.random.SeedSequence(seed.entropy, spawn_key=seed.spawn_key)  # a copy: spawn() counts children
                if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed))
        streams = root.spawn(len(SEED_STREAMS))
        self.rng = {name: np.random.default_rng(s) for name, s in zip(SEED_STREAMS[:3], streams[:3])}
        self.expert_stream = streams[4]
        self.expert_returns = np.zeros(0, np.float32)
        """The return of each expert episode that seeded the lists (:meth:`seed_with_expert`)."""
        g = torch.Generator().manual_seed(int(streams[3].generate_state(1, np.uint64)[0] >> 1))
        self.agent = make_agent(cfg, self.levels, self.tmax, self.device, g, channels=self.world.channels)
        N, R, L = cfg.n_episodes, cfg.rounds, self.levels.n_levels
        self.records = {
            "episode_return": np.zeros(N, np.float32),
            "episode_placed": np.zeros(N, np.int8),
            "episode_time": np.zeros(N, np.float32),
            "step_epsilon": np.zeros((N, self.tmax), np.float32),
            "step_reward": np.zeros((N, self.tmax), np.float32),
            "step_holding": np.zeros((N, self.tmax), np.int8),
            "database_size": np.zeros(N, np.int64),
            **({"episode_grasped": np.zeros(N, np.int8)} if hasattr(self.world, "grasped") else {}),
            "loss": np.zeros((R, L, 2), np.float64),
            "l2": np.zeros((R, L, 2), np.float64),
            "batches": np.zeros((R, L, 2), np.int64),
            "round_time": np.zeros(R, np.float64),
        }
        self.episode = 0
        self.round = 0
        self.timers = Timers()

    @property
    def done(self) -> bool:
        return self.episode >= self.cfg.n_episodes

    # ------------------------------------------------------------------ the loop
    def run(self, on_round: Callable[["Trainer"], None] | None = None, max_rounds: int | None = None) -> None:
        """Play and train until the end (or until ``max_rounds`` more rounds are done); ``on_round`` after each."""
        target = None if max_rounds is None else self.round + max_rounds
        if self.episode == 0 and self.cfg.expert_episodes and not self.expert_returns.size:
            self.seed_with_expert()
        while not self.done and (target is None or self.round < target):
            self.play()
            if self.episode % self.cfg.train_every == 0:
                self._train_round()
                if on_round is not None:
                    on_round(self)

    def play(self) -> None:
        """Play ``n_scenes`` episodes in lockstep (no training round); their experiences join the lists."""
        cfg, w, ag, tm = self.cfg, self.world, self.agent, self.timers
        B, L, e0 = cfg.n_scenes, self.levels.n_levels, self.episode
        start = time.perf_counter()
        eps = np.zeros((L, 2)) if e0 >= cfg.greedy_from else ag.epsilons()
        db_before = sum(len(r) for lv in ag.replay for r in lv)
        t0 = time.perf_counter()
        w.reset(self.rng["scenes"])
        tm.add("world", t0)
        ret, step_eps, step_r, step_hold = self._episodes(w, eps)
        rec = self.records
        sl = slice(e0, e0 + B)
        rec["episode_return"][sl] = ret
        rec["episode_placed"][sl] = w.placed()
        if "episode_grasped" in rec:
            rec["episode_grasped"][sl] = w.grasped
        rec["step_epsilon"][sl] = step_eps
        rec["step_reward"][sl] = step_r
        rec["step_holding"][sl] = step_hold
        rec["database_size"][sl] = db_before + self.tmax * L * np.arange(1, B + 1)
        rec["episode_time"][sl] = (time.perf_counter() - start) / B
        self.episode += B

    def _episodes(self, w, eps: np.ndarray, expert: Callable[[], np.ndarray] | None = None) -> tuple[np.ndarray, ...]:
        """Play the episodes of ``w`` (just reset) to their end, storing every level's experience with the stage's
        reward as its target.  Each decision explores with probability ``eps[level, e.e. status]``, or, given an
        ``expert``, takes the expert's actions through the same exploring path (what the lists hold is then what
        they would hold had the agent taken those actions).  Returns the returns ``(B,)`` and, per stage, the
        epsilons, rewards and e.e. statuses ``(B, tmax)``."""
        ag, tm = self.agent, self.timers
        B, L = w.n_scenes, self.levels.n_levels
        ret = np.zeros(B)
        step_eps = np.zeros((B, self.tmax), np.float32)
        step_r = np.zeros((B, self.tmax), np.float32)
        step_hold = np.zeros((B, self.tmax), np.int8)
        rng = self.rng["explore"]
        for t in range(self.tmax):
            hold = w.holding.astype(np.int64)
            stage = []
            for lv in range(L):
                if expert is not None:   # draws nothing from the exploration stream
                    explore, random_actions = np.ones(B, bool), expert()
                else:
                    u = rng.random(B)
                    counts = w.n_actions(lv)
                    random_actions = (rng.integers(0, counts[0], B) if counts[0] == counts[1]
                                      else rng.integers(0, np.array(counts)[hold]))
                    mask = w.action_mask()
                    if mask is not None:   # uniform over the allowed actions instead
                        pick = rng.random(mask.shape)
                        pick[~mask] = -1.0
                        random_actions = pick.argmax(axis=1)
                    explore = u < eps[lv, hold]
                actions, obs = ag.decide(w, explore, random_actions, tm)
                t0 = time.perf_counter()
                stage.append(ag.store(lv, hold, obs, actions))
                if expert is not None:
                    for h in (GRASP, PLACE):
                        ag.replay[lv][h].set_expert(stage[-1][h])
                t0 = tm.add("replay", t0)
                w.advance(actions)
                t0 = tm.add("world", t0)
                if not ag.renders_own_images:
                    w.observe()
                    tm.add("sense", t0)
            step_eps[:, t] = eps[L - 1, hold]
            step_hold[:, t] = hold
            r = w.rewards.copy()
            step_r[:, t] = r
            ret += r
            for lv, slots in enumerate(stage):
                for h in (GRASP, PLACE):
                    ag.replay[lv][h].set_targets(slots[h], r[hold == h])
            ag.mark_turnable(stage, hold, actions)   # actions: the orientation level's (the stage's last)
        return ret, step_eps, step_r, step_hold

    def seed_with_expert(self) -> None:
        """Fill the lists with ``cfg.expert_episodes`` episodes of the domain's scripted expert before learning
        (DQfD-style): ``n_scenes`` at a time in the batch's world (the rest in a smaller one), scenes drawn from the
        seed's ``expert`` stream, each list pruned to ``max_experiences`` after each batch (the newest kept, as at a
        round).  Their returns go to :attr:`expert_returns`; the episode count and the records stay the agent's."""
        cfg, n = self.cfg, self.cfg.expert_episodes
        rng = np.random.default_rng(self.expert_stream)
        out = []
        while sum(len(r) for r in out) < n:
            B = min(cfg.n_scenes, n - sum(len(r) for r in out))
            w = self.world if B == cfg.n_scenes else cfg.make_world(B)
            t0 = time.perf_counter()
            w.reset(rng)
            self.timers.add("world", t0)
            out.append(self._episodes(w, np.zeros((self.levels.n_levels, 2)), expert=cfg.expert(w))[0])
            for lv in self.agent.replay:
                for r in lv:
                    r.prune()
        self.expert_returns = np.concatenate(out).astype(np.float32)

    def _train_round(self) -> None:
        t0 = time.perf_counter()
        out = self.agent.train_round(self.rng["shuffle"], self.timers, self.workers)
        r = self.round
        self.records["loss"][r] = out[..., 0]
        self.records["l2"][r] = out[..., 1]
        self.records["batches"][r] = out[..., 2]
        self.records["round_time"][r] = time.perf_counter() - t0
        self.timers["train"] += float(self.records["round_time"][r])
        self.round += 1

    # ------------------------------------------------------------------ checkpoints
    def state(self) -> dict[str, np.ndarray]:
        """Everything needed to continue bit for bit, as named numpy arrays (no pickles)."""
        out = {f"agent/{k}": v for k, v in self.agent.state().items()}
        out.update({f"records/{k}": v for k, v in self.records.items()})
        meta = {"episode": self.episode, "round": self.round, "timers": dict(self.timers),
                "rng": {k: g.bit_generator.state for k, g in self.rng.items()}}
        out["meta"] = np.array(json.dumps(meta))
        return out

    def load(self, state) -> None:
        """Continue from :meth:`state` (a dict or an open ``np.load`` archive)."""
        meta = json.loads(str(state["meta"]))
        for k, g in self.rng.items():
            g.bit_generator.state = meta["rng"][k]
        self.episode, self.round = int(meta["episode"]), int(meta["round"])
        self.timers.clear()
        self.timers.update(meta["timers"])
        for k in self.records:
            if f"records/{k}" not in state and k in LATER_RECORDS:   # a checkpoint from before the record existed
                self.records[k][:self.episode] = LATER_RECORDS[k]
                continue
            a = np.asarray(state[f"records/{k}"])
            if a.shape != self.records[k].shape:
                raise ValueError(f"checkpoint record {k} has shape {a.shape}, this config needs {self.records[k].shape}")
            self.records[k][...] = a
        n = len("agent/")
        self.agent.load({k[n:]: np.asarray(state[k]) for k in state.keys() if k.startswith("agent/")})

    def summary(self, last: int = 1000) -> dict:
        """Return statistics over the final ``last`` episodes done (greedy ones when the run has them)."""
        return {"episodes_done": self.episode, "rounds_done": self.round,
                **return_summary(self.records["episode_return"][:self.episode], self.cfg.greedy_from, last),
                "timers_s": {k: round(v, 3) for k, v in sorted(self.timers.items())}}


def return_summary(returns: np.ndarray, greedy_from: int, last: int = 1000) -> dict:
    """Statistics of the returns of the episodes done (float32, as recorded): over the final ``last`` and over
    the greedy ones (from ``greedy_from``); what :meth:`Trainer.summary` records, so that a saved summary can be
    checked against its episodes."""
    e = len(returns)
    ret = returns[max(0, e - last):e]
    greedy = returns[greedy_from:e]
    return {
        "final_episodes": int(ret.size),
        "final_return_mean": float(ret.mean()) if ret.size else None,
        "final_return_std": float(ret.std(ddof=1)) if ret.size > 1 else None,
        "greedy_return_mean": float(greedy.mean()) if greedy.size else None,
    }
