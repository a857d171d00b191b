"""``hsa report``: every quantitative claim of the paper beside ours, with a status and the command
that regenerates ours.

The claims are typed once, from the paper's LaTeX, in ``paper_figs/claims.toml`` (its header
describes the fields and the rules).  For each claim, the function named by its ``source`` (the
:data:`SOURCES` below; one small function per kind of number) computes ours from the saved records
in ``paper_figs/data/`` or from the exact tools' Python APIs (``hsa_theory`` counts, verdicts and
the exact solver; ``hsa_full`` design rules, level presets, configs and networks) and returns an
:class:`Ours`; a source that finds no record raises :class:`Missing`, one whose claim needs
something this project lacks raises :class:`NotHere`.  :func:`judge` then decides the status by the
claim's rule, never by a typed verdict:

* ``no run yet``: the records the source reads do not exist (yet);
* ``not reproducible here``: the claim ``needs`` something we lack (a physical robot, the paper's
  hardware), or its source says so; ours is still shown where we have it;
* ``reproduced`` / ``differs``: the claim's rule holds / fails between ours and the paper's value.

:func:`write_report` writes ``REPORT.md``, ``report.html`` (one offline page, the figures of
``paper_figs/*.png`` embedded as base64) and ``report.json`` (the rows, with the records and tool
calls each row's numbers come from) atomically into a results folder.  Nothing is cached on disk and
nothing in the output depends on the clock, so the same records give the same files byte for byte.

>>> claims = load_claims()
>>> len({c["id"] for c in claims}) == len(claims)
True
"""
from __future__ import annotations

import base64
import html
import json
import math
import os
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

ROOT = Path(__file__).resolve().parents[1]
"""The repository root (paths in the report are shown relative to it)."""
CLAIMS = ROOT / "paper_figs" / "claims.toml"
DATA = ROOT / "paper_figs" / "data"
FIGURES = ROOT / "paper_figs"
STATUSES = ("reproduced", "differs", "not reproducible here", "no run yet")
RULES = ("equal", "abs", "order", "at_least", "holds")
FILES = ("REPORT.md", "report.html", "report.json")
_FIELDS = {"id", "group", "section", "statement", "paper", "paper_text", "unit", "source", "args", "rule", "tol", "needs"}


# ------------------------------------------------------------------------------------ outcomes
@dataclass
class Ours:
    """What a source computed: ``value`` (what the rule compares), ``text`` (how the row shows it),
    ``note`` (a clause on what it is), ``evidence`` (record files read; ``tool: ...`` for exact-tool
    calls) and the ``command`` that regenerates it."""

    value: object
    text: str
    command: str
    evidence: list[str]
    note: str = ""


class Missing(Exception):
    """The records a source reads do not exist (yet): the row is "no run yet"."""

    def __init__(self, reason: str, command: str = ""):
        super().__init__(reason)
        self.reason, self.command = reason, command


class NotHere(Exception):
    """The claim cannot be reproduced with this project (no robot, no 6-DoF system, no 3DNet)."""

    def __init__(self, reason: str, command: str = ""):
        super().__init__(reason)
        self.reason, self.command = reason, command


# ------------------------------------------------------------------------------------ claims
def load_claims(path: Path = CLAIMS) -> list[dict]:
    """The claims of ``path`` (a TOML file), checked: unique ids, known sources and rules."""
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"no claims file {path}") from None
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{path} is not valid TOML ({e})") from None
    claims = doc.get("claims")
    if not isinstance(claims, list) or not claims:
        raise ValueError(f"{path} holds no [[claims]]")
    seen = set()
    for i, c in enumerate(claims):
        where = f"{path}: claim {i} ({c.get('id', 'no id')})"
        for key in ("id", "group", "section", "statement", "paper", "source", "rule"):
            if key not in c:
                raise ValueError(f"{where} lacks {key!r}")
        if set(c) - _FIELDS:
            raise ValueError(f"{where} has unknown field(s) {', '.join(sorted(set(c) - _FIELDS))}")
        if c["id"] in seen:
            raise ValueError(f"{where} repeats the id {c['id']!r}")
        seen.add(c["id"])
        if c["source"] not in SOURCES:
            raise ValueError(f"{where}: unknown source {c['source']!r}; choose one of {', '.join(SOURCES)}")
        if c["rule"] not in RULES:
            raise ValueError(f"{where}: unknown rule {c['rule']!r}; choose one of {', '.join(RULES)}")
        if c["rule"] == "abs" and not isinstance(c.get("tol"), (int, float)):
            raise ValueError(f"{where}: rule abs needs a numeric tol")
        if c["rule"] == "holds" and not isinstance(c["paper"], bool):
            raise ValueError(f"{where}: rule holds needs paper = true or false")
    return claims


def load_figures(path: Path = CLAIMS) -> list[dict]:
    return list(tomllib.loads(Path(path).read_text()).get("figures", []))


# ------------------------------------------------------------------------------------ context
class Context:
    """Where the records are, the claims by id, and the exact tools' results computed once per report
    (in memory only)."""

    def __init__(self, data: Path = DATA, claims: list[dict] | None = None):
        self.data = Path(data)
        self.claims = {c["id"]: c for c in (claims or [])}
        self._memo: dict = {}

    def memo(self, key, fn: Callable):
        if key not in self._memo:
            self._memo[key] = fn()
        return self._memo[key]

    # ---- exact tools
    def counts(self, m: int, n: int) -> dict:
        from hsa_theory.counts import counts
        return self.memo(("counts", m, n), lambda: counts(m, n, method="formula"))

    def verify(self, m: int, n: int, sensor: str, method: str = "auto") -> dict:
        from hsa_theory.grid import Grid
        from hsa_theory.verify import choose_method, decision_records, verify
        grid = Grid(m, n)
        method = choose_method(grid, method)
        records = self.memo(("records", m, n, method), lambda: decision_records(grid, method))
        return self.memo(("verify", m, n, sensor, method),
                         lambda: verify(m, n, sensor, method=method, records=records))

    # ---- records
    def rel(self, p: Path) -> str:
        """``p`` relative to the repository root where it lies inside it."""
        p = Path(p)
        try:
            return str(p.resolve().relative_to(ROOT))
        except ValueError:
            return str(p)

    def runs(self, domain: str) -> Path:
        return self.data / domain


def _files(ctx: Context, folders, names=("episodes.parquet", "summary.json", "task.json", "config.json")) -> list[str]:
    return [ctx.rel(d / f) for d in folders for f in names if (d / f).exists()]


# ------------------------------------------------------------------------------------ formatting
def fmt(v) -> str:
    """A plain rendering of a number, a list of them or a truth value (no rounding beyond 4 significant
    digits for non-integers)."""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return f"{v:,}"
    if isinstance(v, float):
        if v != 0 and (abs(v) >= 1e6 or abs(v) < 1e-3):
            return f"{v:.3g}"
        if v == int(v) and abs(v) < 1e6:
            return f"{int(v):,}" if abs(v) >= 1000 else f"{v:g}"
        return f"{v:.4g}"
    if isinstance(v, (list, tuple)):
        return ", ".join(fmt(x) for x in v) if not any(isinstance(x, (list, tuple)) for x in v) else \
            "; ".join(fmt(x) for x in v)
    return str(v)


def _r(x: float, nd: int = 9) -> float:
    return round(float(x), nd)


# ------------------------------------------------------------------------------------ sources
SOURCES: dict[str, Callable] = {}


def source(fn: Callable) -> Callable:
    SOURCES[fn.__name__] = fn
    return fn


# ---- design rules and level presets (hsa_full)
@source
def design_halving(ctx: Context, max_levels: int = 8) -> Ours:
    """HSA with 2 samples per axis (d halves per level) against a flat grid, for L = 1..max_levels."""
    from hsa_full.core.design import design
    per, flat, ok = [], [], True
    for L in range(1, max_levels + 1):
        r = design(workspace=[1.0] * 3, precision=[2.0 ** -L], samples=[2])
        L_rule = math.ceil(math.log(1.0 / (2.0 ** -L) ** 3, 8) - 1e-9)   # ceil(log8(v0 / alpha))
        ok &= r["levels"] == L == L_rule and r["hsa_actions_per_decision"] == 8 * L
        per.append(r["hsa_actions_per_decision"])
        flat.append(r["flat_actions"])
    return Ours(ok, f"{'yes' if ok else 'no'}: {', '.join(map(str, per))} samples per decision for L = 1..{max_levels} "
                    f"(flat: {flat[0]:,} .. {flat[-1]:,})",
                "hsa design --workspace 1 --precision 0.0078125 --samples 2",
                [f"tool: hsa_full.core.design.design(samples=[2], L = 1..{max_levels})"],
                "HSA grows by 8 per level while the flat count grows 8-fold")


@source
def design_example(ctx: Context, example: int, field: str) -> Ours:
    from hsa_full.core.design import paper_examples
    r = ctx.memo("paper_examples", paper_examples)[example]
    v = r[field]
    return Ours(v, f"{v:,} ({v:.3g})", "hsa design --paper", [f"tool: hsa_full.core.design.paper_examples()[{example}]"],
                r.get("note", r["name"]))


@source
def design_rules(ctx: Context, workspace: float, precision: float, samples: int, largest_object: float) -> Ours:
    from hsa_full.core.design import design
    r = design(workspace=[workspace] * 3, precision=[precision], samples=[samples], largest_object=largest_object)
    v = [_r(x * 100, 6) for lv in r["position_levels"] for x in (lv["z_m"][0], lv["d_m"][0])]
    return Ours(v, fmt(v) + f" (L = {r['levels']})",
                f"hsa design --workspace {workspace} --precision {precision} --samples {samples} "
                f"--largest-object {largest_object}", ["tool: hsa_full.core.design.design"],
                f"{r['hsa_actions_per_decision']} outputs per decision")


def _preset(name: str):
    from hsa_full.core.levels import level_preset
    return level_preset(name)


def _levels_cmd(*presets) -> str:
    return " && ".join(f"hsa levels --preset {p}" for p in presets)


@source
def levels_sizes(ctx: Context, preset: str, what: str) -> Ours:
    lv = _preset(preset)
    if what == "z":
        v = [[_r(x * 100, 6) for x in l.z] for l in lv.levels] + [[_r(x * 100, 6) for x in o.z] for o in lv.orientations]
    elif what == "half_d":
        v = [[_r(x * 50, 6) for x in l.d] for l in lv.levels]
    else:
        raise ValueError(f"levels_sizes: what must be z or half_d, got {what!r}")
    return Ours(v, "; ".join(" x ".join(fmt(x) for x in s) for s in v), _levels_cmd(preset),
                [f"tool: hsa_full.core.levels.level_preset({preset!r})"], f"preset {preset}")


@source
def levels_grid(ctx: Context, preset: str) -> Ours:
    lv = _preset(preset)
    v = [l.samples for l in lv.levels] + [o.samples for o in lv.orientations] + \
        [_r(math.degrees(o.d), 6) for o in lv.orientations]
    return Ours(v, fmt(v), _levels_cmd(preset), [f"tool: hsa_full.core.levels.level_preset({preset!r})"],
                "samples per axis per position level, then orientation samples and their range in degrees")


@source
def levels_image(ctx: Context, preset: str) -> Ours:
    lv = _preset(preset)
    v = [lv.image_px, lv.L] + ([len(lv.orientations)] if lv.orientations else [])
    return Ours(v, fmt(v), _levels_cmd(preset), [f"tool: hsa_full.core.levels.level_preset({preset!r})"],
                "pixels per side, position levels" + (", orientation levels" if lv.orientations else ""))


@source
def levels_zd_xy(ctx: Context, preset: str) -> Ours:
    lv = _preset(preset)
    v = [_r(x * 100, 6) for l in lv.levels for x in (l.z[0], l.d[0])]
    return Ours(v, fmt(v), _levels_cmd(preset), [f"tool: hsa_full.core.levels.level_preset({preset!r})"],
                f"preset {preset}, x (= y) sizes")


@source
def levels_spacing(ctx: Context, presets: list[str]) -> Ours:
    v, z = [], []
    for p in presets:
        c = _preset(p).coverage()
        v.append(_r(max(c["x"]["spacing"], c["y"]["spacing"]) * 1000, 6))
        z.append(_r(c["z"]["spacing"] * 1000, 4))
    return Ours(v, fmt(v) + " mm", _levels_cmd(*presets), [f"tool: hsa_full.core.levels.level_preset(...).coverage() for {', '.join(presets)}"],
                f"finest reachable x, y spacing (z: {fmt(z)} mm)")


@source
def levels_cells(ctx: Context, presets: list[str]) -> Ours:
    v = [[_preset(p).n_cells(i) for i in range(_preset(p).L)] for p in presets]
    return Ours(v, fmt(v), _levels_cmd(*presets), [f"tool: hsa_full.core.levels.level_preset(...).n_cells for {', '.join(presets)}"],
                f"outputs per level of {', '.join(presets)}")


@source
def levels_outputs(ctx: Context, presets: list[str]) -> Ours:
    lvs = [_preset(p) for p in presets]
    v = [lv.outputs_per_decision for lv in lvs]
    place = [lv.outputs_per_place_decision for lv in lvs]
    note = f"outputs per decision of {', '.join(presets)}"
    if place != v:
        note += f" ({fmt(place)} per place decision)"
    return Ours(v, fmt(v), _levels_cmd(*presets),
                [f"tool: hsa_full.core.levels.level_preset(...).outputs_per_decision for {', '.join(presets)}"], note)


@source
def levels_orientation_step(ctx: Context, preset: str) -> Ours:
    o = _preset(preset).orientations[0]
    v = _r(math.degrees(o.d) / o.samples, 6)
    return Ours(v, f"{fmt(v)} degrees", _levels_cmd(preset), [f"tool: hsa_full.core.levels.level_preset({preset!r})"],
                f"{o.samples} grasp angles over {math.degrees(o.d):g} degrees, as the authors' code "
                f"(6 degrees would take {round(math.degrees(o.d) / 6)})")


@source
def levels_leaves(ctx: Context, preset: str) -> Ours:
    lv = _preset(preset)
    return Ours(lv.leaf_actions, f"{lv.leaf_actions:,}", _levels_cmd(preset), [f"tool: hsa_full.core.levels.level_preset({preset!r})"],
                f"distinct e.e. choices of preset {preset} (the flat action space at its precision)")


@source
def levels_same(ctx: Context, a: str, b: str) -> Ours:
    import dataclasses
    x, y = _preset(a), _preset(b)
    same = dataclasses.replace(x, name="") == dataclasses.replace(y, name="")
    return Ours(same, "yes" if same else "no", _levels_cmd(a, b), [f"tool: hsa_full.core.levels.level_preset({a!r}) == level_preset({b!r})"],
                f"presets {a} and {b} {'are' if same else 'are not'} the same level list")


# ---- configs, worlds, networks (hsa_full)
@source
def config_fields(ctx: Context, domain: str, preset: str, fields: list[str]) -> Ours:
    from hsa_full.agents.config import preset as train_preset
    cfg = train_preset(preset, domain=domain)
    v = [getattr(cfg, f) for f in fields]
    v = v[0] if len(v) == 1 else v
    return Ours(v, fmt(v), f"python -c \"from hsa_full.agents.config import preset; print(preset('{preset}', "
                           f"domain='{domain}'))\"",
                [f"tool: hsa_full.agents.config.preset({preset!r}, domain={domain!r})"],
                f"{', '.join(fields)} of the {domain} {preset} preset")


def _world(domain: str):
    if domain == "bottles":
        from hsa_full.bottles.config import BottlesConfig
        return BottlesConfig()
    from hsa_full.upright.config import WorldConfig
    return WorldConfig()


@source
def world_fields(ctx: Context, domain: str, fields: list[str], scale=1.0) -> Ours:
    w = _world(domain)
    scales = scale if isinstance(scale, list) else [scale] * len(fields)
    v: list = []
    for f, s in zip(fields, scales):
        x = getattr(w, f)
        v += [_r(y * s) for y in x] if isinstance(x, tuple) else [_r(x * s)]
    v = v[0] if len(v) == 1 else v
    cls = type(w).__name__
    return Ours(v, fmt(v), f"python -c \"from {type(w).__module__} import {cls}; print({cls}())\"",
                [f"tool: {type(w).__module__}.{cls}()"], f"{', '.join(fields)} of {cls}")


@source
def bottle_heights(ctx: Context) -> Ours:
    from hsa_full.objects.sets import HEIGHT
    v = [_r(h * 100) for h in HEIGHT]
    return Ours(v, fmt(v) + " cm", "python -c \"from hsa_full.objects.sets import HEIGHT; print(HEIGHT)\"",
                ["tool: hsa_full.objects.sets.HEIGHT"], "height range of the procedural bottles")


@source
def sixdof_setup(ctx: Context) -> Ours:
    """``[k, n_ch, n_x, L]`` of the 6-DoF world: images per observation, channels each, pixels, levels."""
    from hsa_full.sixdof.config import SixdofConfig
    from hsa_full.sixdof.world import SixdofBatch
    w = SixdofBatch(1, "sixdof", SixdofConfig(set_size=12))
    n_ch = len(w.channels[0])                       # the sense image's channels (a grasp network's input)
    k = w.images.shape[1] // n_ch                   # the place networks see the sense and hand-contents images
    v = [k, n_ch, w.levels.image_px, w.levels.n_levels]
    return Ours(v, fmt(v), "python -c \"from hsa_full.sixdof.world import SixdofBatch; w = SixdofBatch(1); "
                           "print(w.images.shape, w.levels.n_levels)\"",
                ["tool: hsa_full.sixdof.world.SixdofBatch(1, 'sixdof').images, .levels"],
                "sense image + hand-contents image, 3 orthographic channels each; 3 position levels, then approach, "
                "binormal, approach angles")


@source
def networks(ctx: Context, domain: str, levels: str) -> Ours:
    import torch

    from hsa_full.agents.agent import make_agent
    from hsa_full.agents.config import preset
    cfg = preset("tiny", domain=domain, levels=levels)
    agent = make_agent(cfg, cfg.hsa_levels(), 4, torch.device("cpu"), torch.Generator().manual_seed(0))
    v = sum(len(n) for n in agent.nets)
    return Ours(v, str(v), f"python -c \"...make_agent(preset('tiny', domain='{domain}', levels='{levels}'), ...).nets\"",
                [f"tool: hsa_full.agents.agent.make_agent(levels={levels!r}).nets"],
                f"{len(agent.nets)} levels x {len(agent.nets[0])} e.e. statuses")


def _layers(net, x) -> list[str]:
    import torch
    from torch import nn
    out = []
    with torch.no_grad():
        for m in net:
            y = m(x)
            if isinstance(m, nn.Conv2d):
                k, s = m.kernel_size, m.stride
                out.append([f"{k[0]}x{k[1]} stride {s[0]}", y.shape])
            elif isinstance(m, nn.Linear):
                out.append(["ip", y.shape])
            elif isinstance(m, nn.ReLU):
                out[-1].append("ReLU")
            elif out:
                out[-1][1] = y.shape   # a reshape after the last layer (channels last, flatten)
            x = y
    rows = []
    for r in out:
        shape = tuple(r[1][1:])
        if r[0] == "ip":
            s = f"ip -> {shape[0]}"
        elif len(r) == 2 and len(shape) == 3 and r is out[-1] and shape[0] == shape[1]:
            s = f"{r[0]} -> {'x'.join(map(str, shape))}"   # the output map (x, y, z)
        else:
            c, h, w = shape
            s = f"{r[0]} -> {h}x{w}x{c}"
        rows.append(s + (" ReLU" if len(r) > 2 else ""))
    return rows


@source
def cnn_layers(ctx: Context, domain: str) -> Ours:
    import torch

    from hsa_full.agents.nets import bottles_network, q_network
    if domain == "upright":
        v = _layers(q_network(1, 4, 64), torch.zeros(1, 1, 64, 64))
        cmd = "python -c \"from hsa_full.agents.nets import q_network; print(q_network(1, 4))\""
        ev = ["tool: hsa_full.agents.nets.q_network(1, samples=4, image_px=64)"]
    else:
        x = torch.zeros(1, 2, 48, 48)
        pos, grasp, place = (_layers(bottles_network(2, o, samples=s), x) for o, s in ((216, 6), (60, 0), (3, 0)))
        if pos[:-1] != grasp[:-1] or pos[:-1] != place[:-1]:
            v = pos + grasp + place   # the towers differ: show all (cannot equal the paper's table)
        else:
            v = pos[:-1] + [f"{pos[-1]} | {grasp[-1]} | {place[-1]}"]
        cmd = "python -c \"from hsa_full.agents.nets import bottles_network; print(bottles_network(2, 216, samples=6))\""
        ev = ["tool: hsa_full.agents.nets.bottles_network(2, 216 | 60 | 3)"]
    return Ours(v, "; ".join(v), cmd, ev, "layers of our network, shapes from a forward pass")


# ---- tabular theory (hsa_theory)
@source
def counts_field(ctx: Context, m: int, n: int, field: str) -> Ours:
    c = ctx.counts(m, n)
    v = c[field]
    notes = {"paper_ground_state_actions": f"|S| = {c['paper_ground_states']:.3g} ground states x m^3 = {m ** 3:,} actions",
             "paper_abstract_state_actions": f"2^33 log2(m) t_max = {c['paper_abstract_bound']:.3g} is a bound on states; "
                                             f"x |A| = 8 actions gives {v:.3g}"}
    return Ours(v, f"{v:.3g}", f"hsa counts --m {m} --n {n}", [f"tool: hsa_theory.counts.counts({m}, {n})"],
                notes.get(field, field))


@source
def counts_ground_bound(ctx: Context, m: int, n: int) -> Ours:
    c = ctx.counts(m, n)
    reach, formula = c["reachable_ground_states"], c["paper_ground_states"]
    ok = reach <= formula
    return Ours(ok, f"{'yes' if ok else 'no'}: {reach:.4g} reachable of {formula:.4g} ({reach / formula:.2%})",
                f"hsa counts --m {m} --n {n}", [f"tool: hsa_theory.counts.counts({m}, {n})"],
                "the formula also counts layouts no episode reaches, such as pegs already on disks at t = 0")


@source
def counts_abstract_bound(ctx: Context, m: int, n: int) -> Ours:
    c = ctx.counts(m, n)
    full, bound = c["reachable_observations_full"], c["paper_abstract_bound"]
    ok = full <= bound
    return Ours(ok, f"{'yes' if ok else 'no'}: {full:,} distinct full-sensor observations <= {bound:.3g}",
                f"hsa counts --m {m} --n {n}", [f"tool: hsa_theory.counts.counts({m}, {n})"],
                f"reduced sensor: {c['reachable_observations_reduced']:,} observations")


@source
def grid_levels(ctx: Context, m: int, n: int) -> Ours:
    from hsa_theory.grid import Grid
    v = Grid(m, n).L
    return Ours(v, str(v), f"hsa counts --m {m} --n {n}", [f"tool: hsa_theory.grid.Grid({m}, {n}).L"], "log2(m)")


@source
def optimum(ctx: Context, m: int, n: int) -> Ours:
    from hsa_theory.grid import Grid
    from hsa_theory.solve import overt_values
    g = Grid(m, n)
    v = int(overt_values(g)[0, 0, 0])
    return Ours(v, str(v), f"python -c \"from hsa_theory.solve import overt_values; from hsa_theory.grid import Grid; "
                           f"print(overt_values(Grid({m}, {n}))[0, 0, 0])\"",
                [f"tool: hsa_theory.solve.overt_values(Grid({m}, {n}))"],
                f"V* at t = 0 with an empty hand, t_max = {g.tmax}, by backward induction")


@source
def theorem(ctx: Context, m: int, n: int, sensor: str, method: str = "auto") -> Ours:
    v = ctx.verify(m, n, sensor, method)
    q = v["q_star_irrelevant"]
    ok = bool(q["pairwise"] and q["class"])
    how = "every reachable state enumerated" if v["exhaustive"] else "exact orbit enumeration (symmetry reduction)"
    ce = "" if ok else "; counterexample drawn by hsa verify"
    return Ours(ok, f"{'Q*-irrelevant' if ok else 'not Q*-irrelevant'} ({v['reachable_decision_states']:.3g} states, "
                    f"{v['observation_classes']:,} observation classes)",
                f"hsa verify --m {m} --n {n} --sensor {sensor}" + (f" --method {method}" if method != "auto" else ""),
                [f"tool: hsa_theory.verify.verify({m}, {n}, {sensor!r}, method={v['method']!r})"], how + ce)


@source
def closed_form(ctx: Context, m: int, n: int) -> Ours:
    from hsa_theory.grid import Grid
    from hsa_theory.solve import closed_form_value, overt_values, reachable_orbits
    g = Grid(m, n)
    W, reach = overt_values(g), reachable_orbits(g)
    checked = bad = unreach_bad = 0
    for h in (0, 1):
        for j in range(n + 1 - h):
            for t in range(g.tmax):
                same = int(W[h, j, t]) == closed_form_value(g, h, t)
                if reach[h, j, t]:
                    checked += 1
                    bad += not same
                else:
                    unreach_bad += not same
    ok = bad == 0
    return Ours(ok, f"{'yes' if ok else 'no'}: equal on all {checked} reachable (h, j, t) orbits" if ok else
                f"no: {bad} of {checked} reachable orbits differ",
                "python -m pytest tests/theory/test_solve.py -k closed", [f"tool: hsa_theory.solve.closed_form_value vs overt_values({m}, {n})"],
                f"it fails on {unreach_bad} unreachable orbits (e.g. pegs on disks at t = 0)")


# ---- tabular learning records (paper_figs/data/tabular)
def _tabular(ctx: Context, variant: str):
    from analysis.curves import finished_realizations, load_episodes
    runs = ctx.runs("tabular")
    try:
        done = finished_realizations(runs, variant)
    except FileNotFoundError:
        raise Missing(f"no records of {variant} in {ctx.rel(runs)}/ yet",
                      f"hsa train tabular ... --out {ctx.rel(runs)}") from None
    wide = ctx.memo(("tabular", str(runs), variant), lambda: load_episodes(runs, variant))
    return runs, done, wide


def _tab_cmd(ctx: Context) -> str:
    r = ctx.rel(ctx.runs("tabular"))
    return f"python -m paper_figs.tabular_faulty {r} && python -m paper_figs.tabular_variants {r}"


def _tab_final(wide):
    from analysis.curves import final_performance
    return final_performance(wide, min(1000, max(1, len(wide) // 10)))


@source
def tabular_final(ctx: Context, variant: str) -> Ours:
    runs, done, wide = _tabular(ctx, variant)
    f = _tab_final(wide)
    return Ours(f["mean"], f"{f['mean']:.3f} (95% CI {f['ci'][0]:.3f}-{f['ci'][1]:.3f})", _tab_cmd(ctx), _files(ctx, done),
                f"last {f['episodes']:,} episodes of {f['realizations']} realizations")


@source
def tabular_below(ctx: Context, low: str, high: str) -> Ours:
    (_, d1, w1), (_, d2, w2) = _tabular(ctx, low), _tabular(ctx, high)
    a, b = _tab_final(w1), _tab_final(w2)
    ok = a["ci"][1] < b["ci"][0]
    return Ours(ok, f"{'yes' if ok else 'no'}: {low} {a['mean']:.3f} ({a['ci'][0]:.3f}-{a['ci'][1]:.3f}) vs {high} "
                    f"{b['mean']:.3f} ({b['ci'][0]:.3f}-{b['ci'][1]:.3f})",
                _tab_cmd(ctx), _files(ctx, d1 + d2), "final pegs placed, 95% bootstrap CIs")


@source
def tabular_faster(ctx: Context, fast: list[str], slow: str, level: float) -> Ours:
    import numpy as np

    from analysis.curves import episode_stats
    from paper_figs._tabular import optimum as exact_optimum
    files, reach = [], {}
    for v in [*fast, slow]:
        runs, done, wide = _tabular(ctx, v)
        files += _files(ctx, done)
        mean = episode_stats(wide)["mean"].to_numpy()
        target = level * exact_optimum(runs, v)
        hit = np.flatnonzero(mean >= target)
        reach[v] = int(hit[0]) + 1 if hit.size else None
    s = reach[slow]
    ok = all(reach[f] is not None and (s is None or reach[f] < s) for f in fast)
    text = ", ".join(f"{v} {'never' if e is None else f'{e:,}'}" for v, e in reach.items())
    return Ours(ok, f"{'yes' if ok else 'no'}: {text} episodes", _tab_cmd(ctx), files,
                f"first episode whose mean across realizations reaches {level:.0%} of the exact optimum")


@source
def tabular_realizations(ctx: Context, variants: list[str]) -> Ours:
    v, files = [], []
    for x in variants:
        _, done, _ = _tabular(ctx, x)
        v.append(len(done))
        files += _files(ctx, done, ("config.json",))
    return Ours(v, fmt(v), _tab_cmd(ctx), files, f"finished realizations of {', '.join(variants)}")


@source
def tabular_hours(ctx: Context, variant: str) -> Ours:
    import numpy as np
    _, done, _ = _tabular(ctx, variant)
    secs = [json.loads((d / "config.json").read_text())["wall_seconds"] for d in done]
    h = float(np.mean(secs)) / 3600
    return Ours(h, f"{h:.4f} h ({np.mean(secs):.1f} s)", _tab_cmd(ctx), _files(ctx, done, ("config.json",)),
                f"mean over {len(done)} realizations on this machine")


# ---- upright records (paper_figs/data/upright)
def _upright(ctx: Context, variant: str):
    """``(row of paper_figs._upright.curve, wide returns, finished folders)`` or :class:`Missing`."""
    from analysis.curves import finished_realizations, load_episodes
    from paper_figs._upright import curve
    runs = ctx.runs("upright")

    def load():
        try:
            done = finished_realizations(runs, variant)
        except FileNotFoundError:
            return None
        return curve(runs, variant, 1000)[1], load_episodes(runs, variant, column="return"), done
    got = ctx.memo(("upright", str(runs), variant), load)
    if got is None:
        raise Missing(f"no finished realization of {variant} in {ctx.rel(runs)}/ yet",
                      f"hsa train upright ... --out {ctx.rel(runs)}")
    return got


def _up_cmd(ctx: Context, script: str) -> str:
    return f"python -m paper_figs.{script} {ctx.rel(ctx.runs('upright'))}"


PROTOCOL_FOLDER = "upright_protocol"
"""The data folder of the z-d large protocol trials (``paper_figs.upright_large_protocol``), one subfolder per trial."""
STAGES_FILE = "greedy_stages.json"
"""Where a sessions folder keeps its greedy stage-by-stage records (``paper_figs.upright_large_stages evaluate``)."""


@source
def upright_final(ctx: Context, variant: str, stat: str, sessions: str | None = None) -> Ours:
    """``sessions``: a records folder (under the data folder) with more realizations of ``variant`` in another
    protocol (e.g. float32 where the kept runs are bfloat16); the note then adds
    :func:`paper_figs.upright_large_sessions.summarise`'s count of failed realizations over both folders."""
    row, _, done = _upright(ctx, variant)
    more = _more_sessions(ctx, variant, sessions) if sessions is not None else None
    f = row["final"]
    if stat == "mean":
        v, note = f["mean"], f"last {f['episodes']:,} episodes, mean of {f['realizations']} realizations (95% CI " \
                             f"{f['ci'][0]:.3f}-{f['ci'][1]:.3f})"
    elif stat == "pooled_std":
        v, note = row["pooled_std"], f"std over the last {f['episodes']:,} episodes of {f['realizations']} realizations " \
                                     f"pooled; across realizations {f['std']:.3f}"
    else:
        raise ValueError(f"upright_final: stat must be mean or pooled_std, got {stat!r}")
    command, files = _up_cmd(ctx, "upright_zd_table"), _files(ctx, done)
    if more is not None:
        note += f"; {more['note']}"
        if more["done"]:
            command += f"; {more['command']}"
            files += _files(ctx, more["done"])
    return Ours(v, f"{v:.3f}", command, files, note)


def _more_sessions(ctx: Context, variant: str, sessions: str) -> dict:
    """The realizations of ``variant`` in the data folder ``sessions`` pooled with the kept ones (issue 16 item 1)."""
    from analysis.curves import finished_realizations
    from paper_figs.upright_large_sessions import summarise
    folder = ctx.runs(sessions)
    try:
        done = finished_realizations(folder, variant)
    except FileNotFoundError:
        done = []
    if not done:
        return {"done": [], "note": f"more realizations (issue 16) are not in {ctx.rel(folder)}/ yet"}
    folders = [ctx.runs("upright"), folder]
    preset = variant.rsplit("-", 1)[1]

    res = ctx.memo(("large_sessions", str(folder), variant), lambda: summarise(folders, preset)[1])
    out = {"done": done, "note": f"with {ctx.rel(folder)}/ (upright_large_sessions): {res['verdict']}",
           "command": f"python -m paper_figs.upright_large_sessions {' '.join(ctx.rel(f) for f in folders)}"}
    stages = folder / STAGES_FILE
    if stages.exists():   # greedy episodes stage by stage (paper_figs.upright_large_stages)
        from paper_figs.upright_large_stages import summarise as stage_summary
        got = ctx.memo(("large_stages", str(stages)), lambda: stage_summary(stages))
        out["note"] += f" Stage by stage ({ctx.rel(stages)}, upright_large_stages): {got['verdict']}"
        out["command"] += f"; python -m paper_figs.upright_large_stages table {ctx.rel(stages)}"
    trials = ctx.runs(PROTOCOL_FOLDER)
    if trials.is_dir():   # short trials of ideal and large under one changed protocol field
        from paper_figs.upright_large_protocol import compare
        from paper_figs.upright_large_stages import LOWER
        try:
            got = ctx.memo(("large_protocol", str(trials)), lambda: compare(trials, folders, preset, threshold=LOWER)[1])
        except FileNotFoundError:
            return out
        out["note"] += f" Protocol trials ({ctx.rel(trials)}/, upright_large_protocol, stall line {LOWER:g}): {got['verdict']}"
        out["command"] += (f"; python -m paper_figs.upright_large_protocol {ctx.rel(trials)} "
                           f"{' '.join(ctx.rel(f) for f in folders)} --threshold {LOWER:g}")
    return out


@source
def upright_hours(ctx: Context, variant: str) -> Ours:
    from .upright import threads_text
    row, _, done = _upright(ctx, variant)
    s = json.loads((done[0] / "summary.json").read_text())
    return Ours(row["hours_mean"], f"{row['hours_mean']:.2f} h", _up_cmd(ctx, "upright_runs"), _files(ctx, done),
                f"{row['realizations']} realizations of {row['episodes']:,} episodes ({variant}) on {s.get('device')} with "
                f"{threads_text(s)} each, std {row['hours_std']:.2f} h")


@source
def upright_slower(ctx: Context, slow: str, fast: str, factor: float) -> Ours:
    (a, _, d1), (b, _, d2) = _upright(ctx, slow), _upright(ctx, fast)
    ratio = a["hours_mean"] / b["hours_mean"]
    ok = ratio > factor
    return Ours(ok, f"{'yes' if ok else 'no'}: {a['hours_mean']:.2f} h / {b['hours_mean']:.2f} h = {ratio:.2f}",
                _up_cmd(ctx, "upright_runs"), _files(ctx, d1 + d2),
                f"{slow} over {fast} per realization; the statement asks for a ratio above {factor:g}")


@source
def upright_realizations(ctx: Context, variants: list[str]) -> Ours:
    v, files = [], []
    for x in variants:
        _, _, done = _upright(ctx, x)
        v.append(len(done))
        files += _files(ctx, done, ("config.json",))
    return Ours(v, fmt(v), _up_cmd(ctx, "upright_runs"), files,
                "finished realizations per configuration (the cpu budget: 2 cores)")


def _mean(wide, rows: slice) -> float:
    return float(wide.iloc[rows].to_numpy(dtype="float64").mean())


@source
def upright_early(ctx: Context, first: str, others: list[str], fraction: float) -> Ours:
    got = {v: _upright(ctx, v) for v in [first, *others]}
    means, files = {}, []
    for v, (row, wide, done) in got.items():
        means[v] = _mean(wide, slice(0, int(round(fraction * len(wide)))))
        files += _files(ctx, done)
    n = int(round(fraction * len(got[first][1])))
    ok = all(means[first] > means[o] for o in others)
    return Ours(ok, f"{'yes' if ok else 'no'}: " + ", ".join(f"{v} {m:.3f}" for v, m in means.items()),
                _up_cmd(ctx, "upright_levels"), files, f"mean return over episodes 0-{n - 1:,}")


@source
def upright_eps_higher(ctx: Context, higher: list[str], than: str, last: int) -> Ours:
    means, files = {}, []
    for v in [*higher, than]:
        row, wide, done = _upright(ctx, v)
        g = row["greedy_from"]
        means[v] = _mean(wide, slice(max(0, g - last), g))
        files += _files(ctx, done)
    ok = all(means[h] > means[than] for h in higher)
    return Ours(ok, f"{'yes' if ok else 'no'}: " + ", ".join(f"{v} {m:.3f}" for v, m in means.items()),
                _up_cmd(ctx, "upright_levels"), files, f"mean return over the {last:,} episodes before greedy_from")


def _greedy(row, wide) -> float:
    return _mean(wide, slice(row["greedy_from"], len(wide)))


@source
def upright_greedy_similar(ctx: Context, variants: list[str], tol: float, equal_steps: str | None = None,
                           control: str | None = None) -> Ours:
    """``equal_steps``: the records folder (under the data folder) of the L = 3 runs at L = 1's gradient budget,
    ``control`` that of L = 3 at its own budget in their precision; when they hold finished runs, the note adds
    :func:`paper_figs.upright_equal_steps.compare`'s verdict."""
    means, files = {}, []
    for v in variants:
        row, wide, done = _upright(ctx, v)
        means[v] = _greedy(row, wide)
        files += _files(ctx, done)
    spread = max(means.values()) - min(means.values())
    ok = spread <= tol
    note = f"greedy-phase (epsilon = 0) mean return, the statement read as a spread of at most {tol:g}"
    command = _up_cmd(ctx, "upright_levels")
    if equal_steps is not None:
        from paper_figs.upright_equal_steps import compare
        from analysis.curves import finished_realizations
        steps = ctx.runs(equal_steps)
        ctl = ctx.runs(control) if control is not None and ctx.runs(control).is_dir() else None
        try:
            got, res = ctx.memo(("equal_steps", str(steps)), lambda: compare(ctx.runs("upright"), steps, control=ctl))
        except FileNotFoundError:
            note += f"; the equal-steps runs (issue 16) are not in {ctx.rel(steps)}/ yet"
        else:
            note += f"; equal gradient steps (upright_equal_steps): {res['verdict']}"
            files += _files(ctx, finished_realizations(steps, res["configurations"]["L3-10"]["variant"]))
            command += (f"; python -m paper_figs.upright_equal_steps {ctx.rel(ctx.runs('upright'))} {ctx.rel(steps)}"
                        + (f" --control {ctx.rel(ctl)}" if ctl is not None else ""))
            if ctl is not None:
                files += _files(ctx, finished_realizations(ctl, got["control"]["variant"]))
    return Ours(ok, f"{'yes' if ok else 'no'}: " + ", ".join(f"{v} {m:.3f}" for v, m in means.items())
                + f" (spread {spread:.3f})", command, files, note)


@source
def upright_worse(ctx: Context, worse: list[str], than: str, margin: float) -> Ours:
    means, files = {}, []
    for v in [*worse, than]:
        row, _, done = _upright(ctx, v)
        means[v] = row["final"]["mean"]
        files += _files(ctx, done)
    ok = all(means[w] <= means[than] - margin for w in worse)
    return Ours(ok, f"{'yes' if ok else 'no'}: " + ", ".join(f"{v} {m:.3f}" for v, m in means.items()),
                _up_cmd(ctx, "upright_zd_table"), files, f"last 1,000 episodes; 'much worse' read as at least {margin:g} below")


@source
def upright_similar(ctx: Context, a: str, b: str, tol: float, causes: str | None = None) -> Ours:
    """``causes``: the records folder (under the data folder) of the short lookahead runs that each change one
    protocol field; when it holds finished runs, the note adds :func:`paper_figs.upright_lookahead_causes.compare`'s
    verdict."""
    (ra, _, d1), (rb, _, d2) = _upright(ctx, a), _upright(ctx, b)
    x, y = ra["final"]["mean"], rb["final"]["mean"]
    ok = abs(x - y) <= tol
    note, files, command = f"last 1,000 episodes; 'similarly' read as within {tol:g}", _files(ctx, d1 + d2), \
        _up_cmd(ctx, "upright_lookahead")
    if causes is not None:
        from paper_figs.upright_lookahead_causes import compare
        from analysis.curves import finished_realizations
        folder = ctx.runs(causes)
        try:
            got, res = ctx.memo(("lookahead_causes", str(folder)), lambda: compare(ctx.runs("upright"), folder))
        except FileNotFoundError:
            note += f"; the candidate-cause runs (issue 16) are not in {ctx.rel(folder)}/ yet"
        else:
            note += f"; candidate causes (upright_lookahead_causes): {res['verdict']}"
            command += f"; python -m paper_figs.upright_lookahead_causes {ctx.rel(ctx.runs('upright'))} {ctx.rel(folder)}"
            for k, g in got.items():
                if k not in ("standard", "lookahead"):
                    files += _files(ctx, finished_realizations(Path(g["folder"]), g["variant"]))
    return Ours(ok, f"{'yes' if ok else 'no'}: {a} {x:.3f}, {b} {y:.3f}", command, files, note)


# ---- bottles records (paper_figs/data/bottles)
def _bottles(ctx: Context) -> dict:
    from paper_figs.bottles_curves import configurations
    runs = ctx.runs("bottles")
    return ctx.memo(("bottles", str(runs)), lambda: {c["configuration"]: c for c in configurations(runs, "cpu")})


def _bot_cfg(ctx: Context, name: str):
    from paper_figs.bottles_curves import finished, status
    runs = ctx.runs("bottles")
    cfg = _bottles(ctx)[name]
    done = finished(cfg)
    if not done:
        why = (f"runs in progress ({status(cfg)})" if cfg["runs"] else
               f"no records in {ctx.rel(runs)}/ yet (runs in progress; copied there when finished)")
        raise Missing(f"{name}: {why}", f"hsa train bottles --preset cpu ... --out {ctx.rel(runs)}")
    folders = [runs / cfg["variant"] / r["run"] for r in done]
    return cfg, done, _files(ctx, folders)


def _bot_cmd(ctx: Context, script: str = "bottles_table") -> str:
    return f"python -m paper_figs.{script} {ctx.rel(ctx.runs('bottles'))}"


def _greedy_mean(done: list[dict], metric: str) -> float:
    import numpy as np
    return float(np.mean([r["greedy"][metric] for r in done]))


@source
def bottles_hours(ctx: Context, configuration: str) -> Ours:
    import numpy as np
    _, done, files = _bot_cfg(ctx, configuration)
    h = float(np.mean([r["wall_s"] for r in done])) / 3600
    return Ours(h, f"{h:.2f} h", _bot_cmd(ctx), files, f"{len(done)} realizations ({configuration}), 2 CPU cores")


@source
def bottles_paper_price(ctx: Context) -> Ours:
    from paper_figs.bottles_budget import paper_price
    cfg, done, files = _bot_cfg(ctx, "no clutter")
    cmd = (f"python -m paper_figs.bottles_budget {ctx.rel(ctx.runs('bottles'))} "
           f"{ctx.rel(ctx.runs('bottles').parent / 'bottles_trials')}")
    try:
        p = paper_price([ctx.runs("bottles") / cfg["variant"] / r["run"] for r in done])
    except FileNotFoundError as e:
        raise Missing(f"the kept bottles runs lack their round records ({e})", cmd) from None
    h = p["train_hours_both_cores"]
    return Ours(h, f"{h:.1f} h", cmd, files,
                f"an estimate: {p['minibatches']:,} minibatches x {p['seconds_per_minibatch'] * 1e3:.0f} ms measured by "
                f"{len(done)} kept realizations (one core each), halved for 2 cores; training only")


@source
def bottles_realizations(ctx: Context, configuration: str) -> Ours:
    _, done, files = _bot_cfg(ctx, configuration)
    return Ours(len(done), str(len(done)), _bot_cmd(ctx), files, f"finished realizations ({configuration})")


@source
def bottles_below_upright(ctx: Context, upright: str) -> Ours:
    _, done, files = _bot_cfg(ctx, "no clutter")
    row, wide, udone = _upright(ctx, upright)
    b, u = _greedy_mean(done, "return"), _greedy(row, wide)
    ok = b < u
    return Ours(ok, f"{'yes' if ok else 'no'}: bottles {b:.3f} vs upright {u:.3f}", _bot_cmd(ctx), files + _files(ctx, udone),
                "greedy-phase mean return")


@source
def bottles_clutter_lower(ctx: Context, margin: float) -> Ours:
    _, d1, f1 = _bot_cfg(ctx, "no clutter")
    _, d2, f2 = _bot_cfg(ctx, "clutter")
    a, b = _greedy_mean(d1, "return"), _greedy_mean(d2, "return")
    ok = b < a and a - b <= margin
    return Ours(ok, f"{'yes' if ok else 'no'}: no clutter {a:.3f}, clutter {b:.3f}", _bot_cmd(ctx, "bottles_curves"), f1 + f2,
                f"greedy-phase mean return; 'slightly' read as at most {margin:g} lower")


@source
def bottles_cross(ctx: Context, trained: str, tested: str) -> Ours:
    from paper_figs.bottles_table import cross_groups, read_cross
    path = ctx.runs("bottles") / "bottles_cross.json"
    cmd = f"python -m paper_figs.bottles_cross {ctx.rel(ctx.runs('bottles'))} --out {ctx.rel(ctx.runs('bottles'))}"
    if path.exists():
        g = cross_groups(read_cross(path)).get((trained, tested))
        if g is not None:
            p = g["placed"]
            return Ours(p["mean"], f"{p['mean']:.3f}", cmd, [ctx.rel(path)],
                        f"greedy play of {p['n']} realizations' final networks, {fmt(g['episodes'])} scenes each")
    if trained == tested:   # trained and tested in the same world: the greedy phase of its training runs
        _, done, files = _bot_cfg(ctx, trained)
        v = _greedy_mean(done, "placed")
        return Ours(v, f"{v:.3f}", _bot_cmd(ctx), files, f"greedy phase of the {trained} training runs ({len(done)} realizations)")
    raise Missing(f"no cross-test records ({ctx.rel(path)}) yet: the bottles runs are in progress", cmd)


@source
def bottles_topn(ctx: Context) -> Ours:
    path = ctx.runs("bottles") / "topn" / "bottles_topn.json"
    cmd = (f"python -m paper_figs.bottles_topn {ctx.rel(ctx.runs('bottles'))}/standard-bottles-cpu/r0000 "
           f"--out {ctx.rel(path.parent)}")
    if not path.exists():
        raise Missing(f"no top-n records ({ctx.rel(path)}) yet: the bottles runs are in progress", cmd)
    res = json.loads(path.read_text())
    by = {(c["rank"], c["n"]): c["placed"]["mean"] for c in res["configurations"]}
    common = sorted({n for r, n in by if r == "p"} & {n for r, n in by if r == "q"})
    if not common:
        raise Missing(f"{ctx.rel(path)} does not hold both rankings", cmd)
    n = common[-1]
    p, q = by[("p", n)], by[("q", n)]
    return Ours(p > q, f"{'yes' if p > q else 'no'}: n = {n}: by p {p:.3f}, by Q {q:.3f} bottles placed", cmd, [ctx.rel(path)],
                f"{res['episodes']} greedy episodes per ranking with the reachability model")


# ---- what this project cannot reproduce
def _sixdof(ctx: Context) -> dict:
    from paper_figs.sixdof_curves import configurations
    runs = ctx.runs("sixdof")
    return ctx.memo(("sixdof", str(runs)), lambda: {c["configuration"]: c for c in configurations(runs, "cpu")}
                    if runs.is_dir() else {})


@source
def sixdof_hours(ctx: Context) -> Ours:
    import numpy as np

    from paper_figs.bottles_curves import finished
    runs = ctx.runs("sixdof")
    done = {t: finished(c) for t, c in _sixdof(ctx).items()}
    walls = [r["wall_s"] for rs in done.values() for r in rs if r["wall_s"] is not None]
    cmd = f"python -m paper_figs.sixdof_table table {ctx.rel(runs)}"
    if not walls:
        raise Missing(f"no finished 6-DoF realization in {ctx.rel(runs)}/ yet", "hsa train sixdof --preset cpu "
                      f"--task blocks|mugs|bottles ... (records copied to {ctx.rel(runs)})")
    cfgs = _sixdof(ctx)
    folders = [runs / cfgs[t]["variant"] / r["run"] for t, rs in done.items() for r in rs]
    h = float(np.mean(walls)) / 3600
    per = ", ".join(f"{t} {len(rs)}" for t, rs in done.items() if rs)
    return Ours(h, f"{h:.2f} h", cmd, _files(ctx, folders),
                f"{len(walls)} cpu-preset realization(s) ({per}) of 20,000 episodes, against the earlier system's "
                f"400,000-500,000; 2 CPU cores, one torch thread each")


@source
def sixdof_success(ctx: Context, measure: str, products: list | None = None) -> Ours:
    """Our simulated counterpart of a UR5 number (``paper_figs.sixdof_table``: greedy, held-out objects, one grasp
    and at most one place per episode), per task; without evaluation records, the robot row alone."""
    from paper_figs.sixdof_table import TASKS, rates, records_of, read_eval
    path = ctx.runs("sixdof") / "sixdof_eval.json"
    if not path.exists():
        return robot(ctx, products)
    recs, cfgs = read_eval(path), _sixdof(ctx)
    per = {t: rates(records_of(recs, cfgs[t], "held-out objects") if t in cfgs else []) for t in TASKS}
    vals = [per[t][measure]["mean"] if isinstance(per[t][measure], dict) else per[t][measure] for t in TASKS]
    text = " / ".join("-" if v is None else f"{v:.2f}" if isinstance(v, float) else str(v) for v in vals)
    n = ", ".join(f"{t} {per[t]['realizations']}" for t in TASKS)
    return Ours(vals, text, f"python -m paper_figs.sixdof_table table {ctx.rel(ctx.runs('sixdof'))} --eval "
                f"{ctx.rel(path)}", [ctx.rel(path)],
                f"simulated: greedy play on held-out objects by the UR5 rules, blocks / mugs / bottles; realizations {n}")


@source
def absent(ctx: Context, what: str) -> Ours:
    raise NotHere(f"this project lacks {what}")


@source
def robot(ctx: Context, products: list | None = None) -> Ours:
    parts = []
    for label, a, i, b, j in products or []:
        x = _as_list(ctx.claims[a]["paper"])[i] * _as_list(ctx.claims[b]["paper"])[j]
        parts.append(f"{label} {x:.3g}")
    tail = f" (the paper's own numbers multiply out to: {', '.join(parts)})" if parts else ""
    raise NotHere(f"a physical-robot experiment{tail}")


def _as_list(v) -> list:
    return list(v) if isinstance(v, (list, tuple)) else [v]


# ------------------------------------------------------------------------------------ rules
def _flat(v) -> list:
    if isinstance(v, (list, tuple)):
        return [y for x in v for y in _flat(x)]
    return [v]


def _shape(v):
    return [_shape(x) for x in v] if isinstance(v, (list, tuple)) else None


def compare(rule: str, ours, paper, tol: float | None = None) -> tuple[bool, str]:
    """Whether ``ours`` meets ``rule`` against ``paper``, and the clause that says so.

    A scalar paper value is compared with every element of a list of ours.

    >>> compare("abs", 3.88, 3.91, 0.1)
    (True, '|ours - paper| = 0.03 <= 0.1')
    >>> compare("order", 1.65e12, 1e11)[0], compare("at_least", 53084160, 53000000)[0]
    (False, True)
    """
    if rule == "holds":
        ok = ours is paper or ours == paper
        return ok, "ours agrees with the paper's statement" if ok else "the paper's statement does not hold for ours"
    o, p = _flat(ours), _flat(paper)
    if len(p) == 1 and len(o) > 1:
        p = p * len(o)
    elif _shape(ours) != _shape(paper) and not (len(o) == len(p) == 1):
        return False, f"ours has {len(o)} values where the paper has {len(p)}"
    if any(isinstance(x, str) for x in o + p):
        ok = o == p
        return ok, "ours equals the paper's" if ok else \
            f"ours differs at {', '.join(str(k + 1) for k, (x, y) in enumerate(zip(o, p)) if x != y)}"
    if rule == "equal":
        t = 1e-9 if tol is None else tol
        ok = all(abs(x - y) <= t * max(1.0, abs(y)) for x, y in zip(o, p))
        return ok, "ours equals the paper's" if ok else "ours differs from the paper's value"
    if rule == "abs":
        d = max(abs(x - y) for x, y in zip(o, p))
        ok = d <= tol
        return ok, f"|ours - paper| = {d:.3g} {'<=' if ok else '>'} {tol:g}"
    if rule == "order":
        ratios = [x / y for x, y in zip(o, p)]
        ok = all(0.1 < r < 10 for r in ratios)
        return ok, f"ours / paper = {', '.join(f'{r:.3g}' for r in ratios)}, {'within' if ok else 'not within'} a factor of 10"
    if rule == "at_least":
        ok = all(x >= y for x, y in zip(o, p))
        return ok, f"ours {'>=' if ok else '<'} the paper's"
    raise ValueError(f"unknown rule {rule!r}")


def judge(claim: dict, ctx: Context) -> dict:
    """One row: the claim, ours from its source, the status by the rules in the module doc."""
    fn = SOURCES[claim["source"]]
    paper_text = claim.get("paper_text") or fmt(claim["paper"])
    row = {"id": claim["id"], "group": claim["group"], "section": claim["section"], "statement": claim["statement"],
           "paper": claim["paper"],
           "paper_text": paper_text + (f" {claim['unit']}" if claim.get("unit") and not claim.get("paper_text") else ""),
           "rule": claim["rule"], "tol": claim.get("tol"), "needs": claim.get("needs"),
           "ours": None, "ours_text": "-", "evidence": [], "command": ""}
    try:
        ours = fn(ctx, **claim.get("args", {}))
    except NotHere as e:
        needs = f"; it needs {claim['needs']}" if claim.get("needs") else ""
        return {**row, "status": "not reproducible here", "reason": e.reason + needs, "command": e.command or "-"}
    except Missing as e:
        return {**row, "status": "no run yet", "ours_text": "no run yet", "reason": e.reason, "command": e.command or "-"}
    row.update(ours=ours.value, ours_text=ours.text, evidence=list(ours.evidence), command=ours.command)
    note = f" ({ours.note})" if ours.note else ""
    if claim.get("needs"):
        return {**row, "status": "not reproducible here",
                "reason": f"it needs {claim['needs']}" + (f"; ours: {ours.note}" if ours.note else "")}
    ok, why = compare(claim["rule"], ours.value, claim["paper"], claim.get("tol"))
    return {**row, "status": "reproduced" if ok else "differs", "reason": why + note}


def build(claims_path: Path = CLAIMS, data: Path = DATA, sources: dict | None = None) -> dict:
    """Every claim's row, the figures, and the status counts.  ``sources`` may replace sources by name
    (tests)."""
    claims = load_claims(claims_path)
    ctx = Context(data, claims)
    saved = dict(SOURCES)
    try:
        if sources:
            SOURCES.update(sources)
        rows = [judge(c, ctx) for c in claims]
    finally:
        SOURCES.clear()
        SOURCES.update(saved)
    counts = {s: sum(r["status"] == s for r in rows) for s in STATUSES}
    return {"claims": ctx.rel(Path(claims_path)), "data": ctx.rel(Path(data)), "rows": rows, "counts": counts,
            "figures": _figures(ctx, claims_path)}


def _figures(ctx: Context, claims_path: Path) -> list[dict]:
    out = []
    for f in load_figures(claims_path):
        path = FIGURES / f["path"]
        rec = f.get("records")
        if rec is None:
            records = "drawn without run records"
        elif ctx.runs(rec).is_dir() and any(ctx.runs(rec).iterdir()):
            records = f"drawn from the records in {ctx.rel(ctx.runs(rec))}/"
        else:
            records = (f"its records are not in {ctx.rel(ctx.runs(rec))}/ yet, so the rows above do not use this picture"
                       if path.exists() else f"not drawn yet: no records in {ctx.rel(ctx.runs(rec))}/")
        out.append({"path": str(path), "rel": ctx.rel(path), "exists": path.exists(), "caption": f["caption"],
                    "records": records, "command": f["command"]})
    return out


# ------------------------------------------------------------------------------------ rendering
_RULE_TEXT = {
    "equal": "ours equals the paper's value (lists element by element)",
    "abs": "|ours - paper| <= the claim's tolerance",
    "order": "'on the order of 10^k': within a factor of 10 of 10^k",
    "at_least": "ours >= the paper's value ('over ...')",
    "holds": "the paper's statement (or its negation) is true of ours, read as the claim says",
}


def _md_cell(s) -> str:
    return str(s).replace("|", "\\|").replace("\n", " ")


def render_markdown(rep: dict, out: Path) -> str:
    c = rep["counts"]
    lines = ["# Reproduction report", "",
             f"Every quantitative claim of the paper, typed once from its LaTeX in `{rep['claims']}`, beside ours. "
             f"Ours is computed by `hsa report` (`analysis/report.py`) from the saved records in `{rep['data']}/` and the "
             "exact tools (`hsa counts`, `hsa verify`, `hsa design`, `hsa levels`); no number in the *ours* column is "
             "typed by hand, and the status follows from the claim's rule. Regenerate with "
             f"`hsa report --out {Path(os.path.relpath(out, ROOT)).as_posix() if _inside(out) else out}`.", "",
             "| status | claims |", "|---|---|",
             *[f"| {s} | {c[s]} |" for s in STATUSES], f"| all | {len(rep['rows'])} |", "",
             "Rules: " + "; ".join(f"`{k}`: {v}" for k, v in _RULE_TEXT.items()) + ". A claim that needs what this project "
             "lacks (the robot, the paper's hardware) is *not reproducible here*, with ours shown where we have it; a "
             "claim whose records do not exist yet is *no run yet*.", ""]
    for group in dict.fromkeys(r["group"] for r in rep["rows"]):
        lines += [f"## {group}", "", "| claim | paper | ours | status | why | regenerate ours |", "|---|---|---|---|---|---|"]
        for r in (x for x in rep["rows"] if x["group"] == group):
            cmd = f"`{r['command']}`" if r["command"] not in ("", "-") else "-"
            lines.append("| " + " | ".join(_md_cell(x) for x in (
                f"**{r['id']}**: {r['statement']} *({r['section']})*", r["paper_text"], r["ours_text"],
                f"**{r['status']}**", r["reason"], cmd)) + " |")
        lines.append("")
    lines += ["## Figures", "", "Embedded in `report.html` beside this file.", ""]
    for f in rep["figures"]:
        link = f"[{f['rel']}]({Path(os.path.relpath(f['path'], out)).as_posix()})" if f["exists"] else f"{f['rel']} (not drawn)"
        lines.append(f"- {link}: {f['caption']}; {f['records']}. Regenerate: `{f['command']}`")
    return "\n".join(lines).rstrip() + "\n"


def _inside(p: Path) -> bool:
    try:
        Path(p).resolve().relative_to(ROOT)
        return True
    except ValueError:
        return False


_CSS = """body{font-family:sans-serif;max-width:1400px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;width:100%;margin:1em 0;font-size:13px}th,td{border:1px solid #ccc;padding:4px 6px;
vertical-align:top;text-align:left}th{background:#f3f3f3}code{font-size:12px}.s-reproduced{background:#e3f4e3}
.s-differs{background:#fbe3e3}.s-not{background:#eee}.s-no{background:#fff6d6}figure{margin:2em 0}
img{max-width:100%}figcaption{font-size:13px;color:#444}"""


def _cls(status: str) -> str:
    return {"reproduced": "s-reproduced", "differs": "s-differs", "not reproducible here": "s-not"}.get(status, "s-no")


def render_html(rep: dict, markdown_intro: str) -> str:
    e = html.escape
    c = rep["counts"]
    out = ["<!DOCTYPE html>", "<html><head><meta charset=\"utf-8\"><title>hsa-toolkit reproduction report</title>",
           f"<style>{_CSS}</style></head><body>", "<h1>Reproduction report</h1>",
           f"<p>{e(markdown_intro.replace('`', ''))}</p>",
           "<table><tr><th>status</th><th>claims</th></tr>",
           *[f"<tr class=\"{_cls(s)}\"><td>{e(s)}</td><td>{c[s]}</td></tr>" for s in STATUSES],
           f"<tr><td>all</td><td>{len(rep['rows'])}</td></tr></table>",
           "<p>Rules: " + "; ".join(f"<code>{e(k)}</code>: {e(v)}" for k, v in _RULE_TEXT.items()) + ".</p>"]
    for group in dict.fromkeys(r["group"] for r in rep["rows"]):
        out += [f"<h2>{e(group)}</h2>", "<table><tr><th>claim</th><th>paper</th><th>ours</th><th>status</th><th>why</th>"
                "<th>regenerate ours</th></tr>"]
        for r in (x for x in rep["rows"] if x["group"] == group):
            out.append(f"<tr class=\"{_cls(r['status'])}\"><td><b>{e(r['id'])}</b>: {e(r['statement'])} <i>({e(r['section'])})"
                       f"</i></td><td>{e(r['paper_text'])}</td><td>{e(r['ours_text'])}</td><td><b>{e(r['status'])}</b></td>"
                       f"<td>{e(r['reason'])}</td><td><code>{e(r['command'])}</code></td></tr>")
        out.append("</table>")
    out.append("<h2>Figures</h2>")
    for f in rep["figures"]:
        cap = f"{e(f['caption'])}; {e(f['records'])}. Regenerate: <code>{e(f['command'])}</code>"
        if f["exists"]:
            data = base64.b64encode(Path(f["path"]).read_bytes()).decode()
            out.append(f"<figure><img alt=\"{e(f['rel'])}\" src=\"data:image/png;base64,{data}\"><figcaption>{e(f['rel'])}: "
                       f"{cap}</figcaption></figure>")
        else:
            out.append(f"<p>{e(f['rel'])} (not drawn): {cap}</p>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"


def write_report(out: Path, claims: Path = CLAIMS, data: Path = DATA, sources: dict | None = None) -> dict:
    """Build the report and write :data:`FILES` into the results folder ``out`` (atomically)."""
    from analysis.results import prepare_results_dir, write_json, write_text
    t0 = time.perf_counter()
    rep = build(claims, data, sources)
    out = prepare_results_dir(Path(out))
    md = render_markdown(rep, out)
    intro = md.split("\n\n")[1]
    write_text(out / "REPORT.md", md)
    write_text(out / "report.html", render_html(rep, intro))
    write_json(out / "report.json", {k: v for k, v in rep.items() if k != "figures"} |
               {"figures": [{k: v for k, v in f.items() if k != "path"} for f in rep["figures"]]})
    return {"out": str(out), "files": list(FILES), "counts": rep["counts"], "claims": len(rep["rows"]),
            "seconds": round(time.perf_counter() - t0, 1)}
