"""`syn2real params`: validate params.yaml, switch it to a profile, or write its JSON schema.

    syn2real params check                       # validate every section and the files it names; exit 1 if bad
    syn2real params schema                      # write workflow/schemas/params.schema.json (Snakemake validate())
    syn2real params view --variant ra-full --prior data/prior/nuscenes/dist_day.tsv \
        --out data/checked/train_ra/nuscenes-ra-full    # what only ra-full reads: keys (+ Dist_day for KL)
    syn2real params use params/tiny.yaml        # merge a profile over the current params.yaml
    syn2real params use params/nuscenes.yaml --set data.roots.nuscenes=/data/nuscenes

A profile is an override file: its mappings are merged key by key over params.yaml, everything else replaces.
The merged result is validated before params.yaml is (atomically) rewritten, so a bad profile changes nothing.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import yaml

from syn2real.config import (default_params_path, SCHEMA_PATH, ParamsError, deep_merge, merges_recursively, missing_files, params_schema,
                              parse_params, ra_variant_view, reads_prior, read_yaml, validate_all, VIEW_PARAMS,
                              VIEW_PRIOR)
from syn2real.errors import DataError
from syn2real.io import atomic_path, write_json, write_text


def parse_assignment(text: str) -> dict[str, Any]:
    """'a.b.c=value' -> {'a': {'b': {'c': value}}}, value parsed as YAML (numbers, booleans, lists)."""
    if "=" not in text:
        raise ParamsError(f"--set expects KEY=VALUE with a dotted key, got {text!r}.")
    key, raw = text.split("=", 1)
    value: Any = yaml.safe_load(raw) if raw else ""
    if isinstance(value, str):
        try:  # YAML 1.1 reads "5e-4" (no dot) as a string; on the command line it means a number
            value = float(value) if any(c in value for c in "eE.") else int(value)
        except ValueError:
            pass
    for part in reversed(key.strip().split(".")):
        value = {part: value}
    return value


def write_view(out: Path, params: Any, variant: str, prior_table: Path | None) -> None:
    """Stage train_ra_params: folder `out` with what only RA `variant` reads, as one dependency of its
    trainings: params.json (`config.ra_variant_view`) and, for the KL prior, a copy of Dist_day."""
    view = ra_variant_view(params.train_ra, variant, params.prior)
    kl = reads_prior(params.train_ra.variants[variant])
    if kl and (prior_table is None or not Path(prior_table).is_file()):
        raise DataError(f"RA variant {variant!r} has the KL prior, which reads Dist_day, but the prior table "
                        f"{str(prior_table)!r} does not exist; run `dvc repro prior` (or `syn2real prior`) "
                        f"and pass its dist_day.tsv as --prior.")
    with atomic_path(out, directory=True) as tmp:
        write_json(tmp / VIEW_PARAMS, view)
        if kl:
            (tmp / VIEW_PRIOR).write_bytes(Path(prior_table).read_bytes())


def merged_params(base: dict, profiles: list[dict], assignments: list[str]) -> dict:
    merged = base
    for override in profiles + [parse_assignment(a) for a in assignments]:
        merged = deep_merge(merged, override)
    validate_all(merged)
    return merged


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="syn2real params", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("action", choices=["check", "use", "schema", "view"])
    parser.add_argument("profiles", nargs="*", type=Path, help="override files merged in order")
    parser.add_argument("--set", dest="assignments", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--params", type=Path, default=Path(default_params_path()))
    parser.add_argument("--out", type=Path, default=SCHEMA_PATH, help="schema / view: where to write it")
    parser.add_argument("--variant", help="view: the RA variant (a key of train_ra.variants)")
    parser.add_argument("--prior", type=Path, help="view: data/prior/<ds>/dist_day.tsv (copied for a KL variant)")
    parser.add_argument("--stamp", type=Path, default=None,
                        help="check: also write this file, whose content is the same whenever the params are "
                             "valid (stage check_params: every stage depends on it, so it runs first)")
    args = parser.parse_args(argv)
    if args.action == "schema":
        write_json(args.out, params_schema())
        print(f"{args.out}: JSON schema of params written.")
        return 0
    base = read_yaml(args.params)
    if args.action == "view":
        write_view(args.out, parse_params(base), args.variant, args.prior)
        return 0
    if args.action == "check":
        missing = missing_files(parse_params(base))
        if missing:
            raise ParamsError(" ".join(missing))
        if args.stamp:
            write_text(args.stamp, "params valid\n")
        print(f"{args.params}: all sections valid.")
        return 0
    overrides = [read_yaml(p) for p in args.profiles]
    merged_params(base, overrides, args.assignments)  # validate first: a bad profile changes nothing
    write_text(args.params, rewrite_preserving_comments(args.params.read_text(), overrides
                                                        + [parse_assignment(a) for a in args.assignments]))
    print(f"{args.params}: merged {', '.join(map(str, args.profiles)) or 'assignments'}; validated.")
    return 0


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
    from io import StringIO

    from ruamel.yaml import YAML

    rt = YAML()
    rt.width = 4096  # never fold a long line: the file stays as its author wrapped it
    rt.representer.add_representer(type(None), lambda r, _: r.represent_scalar("tag:yaml.org,2002:null", "null"))
    doc = rt.load(text)
    for override in overrides:
        _merge_into(doc, override)
    out = StringIO()
    rt.dump(doc, out)
    expected = yaml.safe_load(text) or {}
    for override in overrides:
        expected = deep_merge(expected, override)
    try:
        written = yaml.safe_load(out.getvalue())
    except yaml.YAMLError:
        written = None
    if written != expected:  # never write a file that does not say what was asked
        raise ParamsError("could not rewrite params.yaml with its comments kept (ruamel produced a different "
                          "document); nothing was changed: edit the key by hand or pass a smaller --set.")
    return out.getvalue()
