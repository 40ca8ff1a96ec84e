"""`syn2real params`: validate params.yaml, switch it to a profile, write its seed replicates or its JSON schema.

    syn2real params check                       # validate every section and the files it names; exit 1 if bad
    syn2real params schema                      # write workflow/schemas/params.schema.json (Snakemake validate())
    syn2real params view --variant ra-full --prior data/prior/nuscenes/dist_day.tsv \
        --out data/checked/train_ra/nuscenes-ra-full    # what only ra-full reads: keys (+ Dist_day for KL)
    syn2real params use params/tiny.yaml        # merge a profile over the current params.yaml
    syn2real params use params/nuscenes.yaml --set data.roots.nuscenes=/data/nuscenes
    syn2real params seeds 2 3                   # seed replicates 2 and 3 of the runs replicated now
    syn2real params seeds 2 --runs nuscenes-sa-cv nuscenes-ra-full   # ... of these runs (RA: with its SA start)
    syn2real params seeds                       # no replicates

A profile is an override file: its mappings are merged key by key over params.yaml, everything else replaces.
The merged result is validated before params.yaml is (atomically) rewritten, so a bad profile changes nothing.
`seeds` writes the replicate entries of the dag run tables (syn2real.replicates): adding a seed adds stages to
both runners and changes none that ran.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import yaml

from syn2real.config import (default_params_path, SCHEMA_PATH, ParamsError, deep_merge, missing_files, params_schema,
                              parse_params, ra_variant_view, reads_prior, read_yaml, validate_all, VIEW_PARAMS,
                              VIEW_PRIOR)
from syn2real.errors import DataError
from syn2real.io import atomic_path, write_json, write_text
from syn2real.params_text import rewrite_preserving_comments, rewrite_tables
from syn2real.replicates import TABLES, replicated_runs, with_seeds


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
    parser.add_argument("action", choices=["check", "use", "schema", "view", "seeds"])
    parser.add_argument("operands", nargs="*", metavar="PROFILE|SEED",
                        help="use: override files merged in order; seeds: the replicate seeds")
    parser.add_argument("--runs", nargs="+", default=None, metavar="NAME",
                        help="seeds: plain runs to replicate (default: those replicated now)")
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
    if args.action == "seeds":
        return set_seeds(args.params, args.operands, args.runs)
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
    overrides = [read_yaml(Path(p)) for p in args.operands]
    merged_params(base, overrides, args.assignments)  # validate first: a bad profile changes nothing
    write_text(args.params, rewrite_preserving_comments(args.params.read_text(), overrides
                                                        + [parse_assignment(a) for a in args.assignments]))
    print(f"{args.params}: merged {', '.join(args.operands) or 'assignments'}; validated.")
    return 0


def set_seeds(path: Path, seeds: list[str], runs: list[str] | None) -> int:
    """`syn2real params seeds`: exactly these replicate seeds in the dag run tables, validated, then written."""
    if not all(s.isdigit() for s in seeds):
        raise ParamsError(f"`syn2real params seeds` takes seed numbers (0, 1, 2, ...), got {seeds}.")
    base = read_yaml(path)
    dag = base["dag"]
    runs = replicated_runs(dag) if runs is None else runs
    if seeds and not runs:
        raise ParamsError("no run has a seed replicate yet, so there is none to extend: name the runs, e.g. "
                          "`syn2real params seeds 2 --runs nuscenes-sa-cv nuscenes-ra-full`.")
    try:
        tables = with_seeds(dag, [int(s) for s in seeds], runs, base["train_ra"]["init_from"])
    except ValueError as err:
        raise ParamsError(str(err)) from None
    validate_all({**base, "dag": {**dag, **tables}})  # e.g. a seed equal to a plain run's: nothing is written
    write_text(path, rewrite_tables(path.read_text(), "dag", tables))
    before, after = (sum(len(t[n]) for n in TABLES) for t in (dag, tables))
    print(f"{path}: replicate seeds {', '.join(seeds) or 'none'} of {', '.join(runs)}; {len(tables['evals'])} evaluations, "
          f"{after - before:+d} entries; validated.")
    return 0
