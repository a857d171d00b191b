"""Command-line options generated from the configs' dataclass fields, so the CLI cannot drift from them.

Each config (``TabularConfig``, ``TrainConfig``, ``WorldConfig``, ``BottlesConfig``) documents a
field with the string literal under it.  :func:`field_docs` reads those strings, :func:`add_options`
turns chosen fields into ``--field-name`` options whose help is that text and whose default is
shown from the field (the option itself defaults to ``None``, so a config built from the given
options alone keeps every other default in one place: the dataclass), and :func:`fields_table`
prints every field a ``--set FIELD=VALUE`` may change.

>>> import argparse
>>> from hsa_theory.learners import TabularConfig
>>> p = argparse.ArgumentParser()
>>> add_options(p, TabularConfig, ["m", "alpha"])
>>> a = p.parse_args(["--m", "8"])
>>> given(a, TabularConfig, ["m", "alpha"])
{'m': 8}
>>> p._option_string_actions["--m"].help
'Grid side, a power of two. (default 16)'
"""
from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import re
import textwrap
from functools import lru_cache

_ROLE = re.compile(r":[a-z]+:`~?([^`]+)`")   # :class:`hsa_full.upright.config.WorldConfig` -> the path


def plain(text: str) -> str:
    """A docstring's reStructuredText made plain for a terminal: ``x`` -> x, :mod:`a.b` -> a.b.

    >>> plain("``standard`` or :class:`~hsa_full.upright.config.WorldConfig`")
    'standard or hsa_full.upright.config.WorldConfig'
    """
    return " ".join(_ROLE.sub(r"\1", text).replace("``", "").split())


@lru_cache(maxsize=None)
def field_docs(cls) -> dict[str, str]:
    """The string literal written under each field of the dataclass ``cls``, made :func:`plain`.

    >>> from hsa_full.upright.config import WorldConfig
    >>> field_docs(WorldConfig)["n_pegs"]
    'Pegs per scene (original nObjects).'
    """
    body = ast.parse(textwrap.dedent(inspect.getsource(cls))).body[0].body
    docs = {}
    for node, after in zip(body, body[1:]):
        if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and isinstance(after, ast.Expr)
                and isinstance(after.value, ast.Constant) and isinstance(after.value.value, str)):
            docs[node.target.id] = plain(after.value.value)
    missing = [f.name for f in dataclasses.fields(cls) if f.name not in docs]
    if missing:
        raise TypeError(f"{cls.__name__} fields without a docstring: {', '.join(missing)}")
    return docs


def _shown(value) -> str:
    if isinstance(value, tuple):
        return ",".join(str(x) for x in value) or "none"
    if isinstance(value, float):
        return f"{value:g}"
    return "none" if value is None else str(value)


_KIND = {int: "integers", float: "numbers", str: "names"}


def _parser_of(f: dataclasses.Field, default):
    """An argparse ``type`` for the field ``f`` (tuples: comma-separated, typed by their annotation)."""
    if isinstance(default, bool):
        return None
    if isinstance(default, tuple):
        from hsa_full.core.settings import tuple_item   # (cls is a config of hsa_theory or hsa_full: both loaded)
        item = tuple_item(f) or str

        def parse(s: str) -> tuple:
            try:
                return tuple(item(x.strip()) for x in s.split(",") if x.strip())
            except ValueError:
                raise argparse.ArgumentTypeError(f"expected comma-separated {_KIND[item]}, got {s!r}") from None
        return parse
    if default is None and str(f.type).replace(" ", "") in ("int|None", "Optional[int]"):
        return int   # an optional integer (tmax: None is the paper's)
    return type(default) if isinstance(default, (int, float)) else str


def add_options(parser: argparse.ArgumentParser, cls, names, *, flags: dict | None = None,
                defaults: dict | None = None, extra: dict | None = None, choices: dict | None = None) -> None:
    """Add ``--name`` options for the fields ``names`` of the dataclass ``cls``.

    Help: the field's docstring, ``extra[name]`` appended, then ``(default X)`` with X the field's
    default or ``defaults[name]`` (a text, e.g. "the preset's").  ``flags[name]`` replaces the
    option string (``--clutter`` for ``n_clutter``); ``choices[name]`` limits the values.  Every option defaults to ``None``: read the
    given ones with :func:`given`.
    """
    docs = field_docs(cls)
    by_name = {f.name: f for f in dataclasses.fields(cls)}
    for name in names:
        f = by_name[name]
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        shown = (defaults or {}).get(name, _shown(default))
        text = " ".join(x for x in (docs[name], (extra or {}).get(name, "")) if x) + f" (default {shown})"
        flag = (flags or {}).get(name, "--" + name.replace("_", "-"))
        kind = _parser_of(f, default)
        if kind is None:
            parser.add_argument(flag, dest=name, action=argparse.BooleanOptionalAction, default=None,
                                help=text.replace("%", "%%"))
        else:
            options = (choices or {}).get(name)
            parser.add_argument(flag, dest=name, type=kind, default=None, help=text.replace("%", "%%"),
                                choices=options, metavar=None if options else name.upper())


def given(args: argparse.Namespace, cls, names=None) -> dict:
    """The fields of ``cls`` (or of ``names``) that the command line set: ``{name: value}``."""
    names = [f.name for f in dataclasses.fields(cls)] if names is None else names
    return {n: getattr(args, n) for n in names if getattr(args, n, None) is not None}


def fields_table(cfg, prefix: str = "") -> str:
    """Every field of the config instance ``cfg``: name, its value here, and its docstring.

    >>> from hsa_full.upright.config import WorldConfig
    >>> print(fields_table(WorldConfig()).splitlines()[0])
    n_pegs = 2: Pegs per scene (original nObjects).
    """
    docs = field_docs(type(cfg))
    return "\n".join(f"{prefix}{f.name} = {_shown(getattr(cfg, f.name))}: {docs[f.name]}"
                     for f in dataclasses.fields(cfg))
