"""The report's sources of numbers from ``hsa_full``'s tools: design rules, level presets, configs, worlds and
networks (no records read)."""
from __future__ import annotations

import math

from ..context import Context, Ours, _r, fmt, source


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
