"""The one ``--set FIELD=VALUE`` parser of every frozen config (the domains' worlds, training)."""
from __future__ import annotations

import re
from dataclasses import fields, replace


def apply_settings(cfg, assignments, what: str = "world setting", fixed: tuple = (), hint: str = ""):
    """A copy of the frozen dataclass ``cfg`` with ``FIELD=VALUE`` strings applied, each typed by the field:
    the one ``--set`` parser of every config (world, bottles, training).

    Booleans read ``true``/``false``/``1``/``0``, tuples ``a,b`` (of numbers, or of names where the
    field holds names), ``none`` clears an optional number.  ``what`` names the settings in
    errors; ``fixed`` fields cannot be set this way (they have their own options); ``hint`` ends the
    list of fields in the error for an unknown one (e.g. ``or world.FIELD``).

    >>> from dataclasses import dataclass
    >>> @dataclass(frozen=True)
    ... class Demo:
    ...     settle: bool = True
    ...     size: tuple = (0.01, 0.02)
    >>> apply_settings(Demo(), ["settle=false", "size=0.03,0.04"])
    Demo(settle=False, size=(0.03, 0.04))
    """
    changes = {}
    by_name = {f.name: f for f in fields(cfg)}
    names = [n for n in by_name if n not in fixed]
    for a in assignments:
        name, eq, text = a.partition("=")
        name = name.strip().replace("-", "_")
        if not eq or name not in names:
            raise ValueError(f"{what} must be FIELD=VALUE with FIELD one of {', '.join(names)}"
                             f"{' ' + hint if hint else ''}; got {a!r}")
        old = getattr(cfg, name)
        kind = {bool: "true or false", int: "an integer", float: "a number", str: "a name",
                tuple: "comma-separated values"}.get(type(old), "a number or none")
        try:
            if isinstance(old, bool):
                if text.lower() not in ("true", "false", "1", "0"):
                    raise ValueError
                changes[name] = text.lower() in ("true", "1")
            elif isinstance(old, int):
                changes[name] = int(text)
            elif isinstance(old, tuple):
                item = tuple_item(by_name[name])   # the annotation says, even where the tuple is empty
                words = item is str or (item is None and old and all(isinstance(x, str) for x in old))
                kind = "comma-separated names" if words else "comma-separated numbers"
                changes[name] = tuple(x.strip() if words else float(x) for x in text.split(",") if x.strip())
                if not words and len(old) == 2 and len(changes[name]) != 2:
                    raise ValueError(f"{what} {name} is a range: two numbers lo,hi (e.g. "
                                     f"{name}={old[0]:g},{old[1]:g}); got {text!r}")
            elif isinstance(old, str):
                changes[name] = text
            else:   # float, or None for an optional number
                changes[name] = None if text.lower() == "none" else float(text)
        except ValueError as e:
            if str(e).startswith(what):
                raise
            raise ValueError(f"{what} {name}: cannot read {text!r} as {kind}") from None
    return replace(cfg, **changes)


def tuple_item(f) -> type | None:
    """The item type (``int``, ``float`` or ``str``) that the annotation of the tuple field ``f`` names, or
    ``None`` where it names none (a bare ``tuple``).

    >>> from dataclasses import dataclass, fields
    >>> @dataclass
    ... class Demo:
    ...     families: tuple[str, ...] | None = ()
    >>> tuple_item(fields(Demo)[0]).__name__
    'str'
    """
    text = f.type if isinstance(f.type, str) else str(f.type)
    return next((t for t in (int, float, str) if re.search(rf"\b{t.__name__}\b", text)), None)
