"""params.yaml rewritten in place with its comments kept (ruamel round trip), and checked to read back as asked.

`syn2real params use` merges profiles and ``--set`` values through `rewrite_preserving_comments`;
`syn2real params seeds` replaces the dag run tables' entries through `rewrite_tables`. Either refuses to write
a document that would not read back as the requested one.
"""

from __future__ import annotations

from io import StringIO
from typing import Any, Mapping

import yaml

from syn2real.config import ParamsError, deep_merge, merges_recursively


def _like(old: Any, value: Any) -> Any:
    """`value` as a ruamel node styled like the `old` one (flow or block) and keeping its end-of-line
    comment: a bare list put where a commented flow list was lets ruamel misplace that comment."""
    from ruamel.yaml.comments import CommentedMap, CommentedSeq

    if isinstance(value, list) and isinstance(old, (CommentedSeq, list)):
        new = CommentedSeq(value)
    elif isinstance(value, dict) and isinstance(old, (CommentedMap, dict)):
        new = CommentedMap(value)
    else:
        return value
    scalars = isinstance(value, list) and all(not isinstance(v, (list, dict)) for v in value)
    if scalars or (hasattr(old, "fa") and old.fa.flow_style()):  # params.yaml writes lists as [a, b]
        new.fa.set_flow_style()
    if getattr(old, "ca", None) is not None:
        new._yaml_comment = old.ca
    return new


def _merge_into(node: Any, override: dict, path: str = "") -> None:
    for key, value in override.items():
        sub = f"{path}.{key}" if path else str(key)
        if merges_recursively(sub, value, node.get(key)):
            _merge_into(node[key], value, sub)
        else:
            node[key] = _like(node.get(key), value)


def rewrite_preserving_comments(text: str, overrides: list[dict]) -> str:
    """Apply overrides to YAML text with ruamel's round-trip mode, so the per-key comments survive."""
    rt = _round_trip()
    doc = rt.load(text)
    for override in overrides:
        _merge_into(doc, override)
    expected = yaml.safe_load(text) or {}
    for override in overrides:
        expected = deep_merge(expected, override)
    return _dumped_as(rt, doc, expected, "edit the key by hand or pass a smaller --set")


def rewrite_tables(text: str, section: str, tables: Mapping[str, Mapping[str, Any]]) -> str:
    """Give the tables of `section` (``dag``: name -> entry) exactly the entries of `tables`: entries that
    stay keep their place and comments, dropped ones go, new ones are appended as one-line flow mappings."""
    from ruamel.yaml.comments import CommentedMap

    rt = _round_trip()
    doc = rt.load(text)
    expected = yaml.safe_load(text)
    for name, entries in tables.items():
        node = doc[section][name]
        for key in [k for k in node if k not in entries]:
            del node[key]
        for key, entry in entries.items():
            if key not in node:
                node[key] = CommentedMap(entry)
                node[key].fa.set_flow_style()
        expected[section][name] = dict(entries)
    return _dumped_as(rt, doc, expected, "edit the tables by hand")


def _round_trip() -> Any:
    from ruamel.yaml import YAML

    rt = YAML()
    rt.width = 4096  # never fold a long line: the file stays as its author wrapped it
    rt.preserve_quotes = True
    rt.representer.add_representer(type(None), lambda r, _: r.represent_scalar("tag:yaml.org,2002:null", "null"))
    return rt


def _dumped_as(rt: Any, doc: Any, expected: Any, fallback: str) -> str:
    """`doc` as text, if it reads back as `expected` (never write a file that does not say what was asked)."""
    out = StringIO()
    rt.dump(doc, out)
    try:
        written = yaml.safe_load(out.getvalue())
    except yaml.YAMLError:
        written = None
    if written != expected:
        raise ParamsError(f"could not rewrite params.yaml with its comments kept (ruamel produced a different "
                          f"document); nothing was changed: {fallback}.")
    return out.getvalue()
