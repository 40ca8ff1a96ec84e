"""Which of our runs fill which row of the paper's tables (Tables 1-4 and supplementary S1).

A row names the metrics file ``reports/metrics/<test>/<model_ds>-<run>-<frames>.json`` and the published row
(``method`` in ``paper_results.csv``) it corresponds to, if any.
"""

from __future__ import annotations

import dataclasses


@dataclasses.dataclass(frozen=True)
class RowSpec:
    label: str                    # what our row is called in the table
    model_ds: str                 # dataset the model was trained on
    run: str                      # run folder name under models/<model_ds>/
    frames: str                   # single | multi | mono
    published: str | None = None  # matching paper row (method column of paper_results.csv)


@dataclasses.dataclass(frozen=True)
class Claim:
    """A relative improvement, computed the way the paper states its claims: for each condition,
    (baseline - ours) / baseline for errors ((ours - baseline) / baseline for delta1), then the mean."""

    ours: str          # row label
    baseline: str      # row label
    conditions: tuple[str, ...]
    note: str


@dataclasses.dataclass(frozen=True)
class TableSpec:
    name: str                      # output stem, e.g. table1
    paper_table: str               # table id in paper_results.csv
    title: str
    test: str                      # test dataset (metrics sub-folder)
    conditions: tuple[str, ...]
    rows: tuple[RowSpec, ...]
    claims: tuple[Claim, ...]


MANYDEPTH_MD4ALL = "Manydepth [manydepth]+[gasperini_morbitzer2023md4all]"
_NU = "nuscenes"

TABLES: tuple[TableSpec, ...] = (
    TableSpec("table1", "1", "nuScenes-like test (day / night / rain)", _NU, ("day", "night", "rain"), (
        RowSpec("Reference: constant depth (train-set median)", _NU, "constant", "single"),
        RowSpec("Reference: untrained network, multi", _NU, "untrained", "multi"),
        RowSpec("Ours Monodepth2-style (mono teacher)", _NU, "day", "mono", "Monodepth2 [godard2019digging]"),
        RowSpec("Manydepth (day model), single", _NU, "day", "single"),
        RowSpec("Manydepth (day model), multi", _NU, "day", "multi", "Manydepth [manydepth]"),
        RowSpec("Manydepth + md4all (sa-ld)", _NU, "sa-ld", "multi", MANYDEPTH_MD4ALL),
        RowSpec("Ours-Single (ra-full)", _NU, "ra-full", "single", "Ours-Single"),
        RowSpec("Ours-Multi (ra-full)", _NU, "ra-full", "multi", "Ours-Multi"),
    ), (
        Claim("Ours-Multi (ra-full)", "Manydepth + md4all (sa-ld)", ("night", "rain"), "adverse conditions"),
        Claim("Ours-Multi (ra-full)", "Manydepth + md4all (sa-ld)", ("day", "night", "rain"), "all conditions"),
        Claim("Ours-Multi (ra-full)", "Manydepth (day model), multi", ("night", "rain"), "adverse conditions"),
    )),
    TableSpec("table2", "2", "RobotCar-like test, single-frame (day / night)", "robotcar", ("day", "night"), (
        RowSpec("Ours Monodepth2-style (mono teacher)", "robotcar", "day", "mono", "Monodepth2 [godard2019digging]"),
        RowSpec("Manydepth (day model)", "robotcar", "day", "single", "Manydepth [manydepth]"),
        RowSpec("Manydepth + md4all (sa-ld)", "robotcar", "sa-ld", "single", MANYDEPTH_MD4ALL),
        RowSpec("Ours-Single (ra-full)", "robotcar", "ra-full", "single", "Ours-Single"),
    ), (
        Claim("Ours-Single (ra-full)", "Manydepth + md4all (sa-ld)", ("night",), "adverse conditions"),
        Claim("Ours-Single (ra-full)", "Manydepth + md4all (sa-ld)", ("day", "night"), "all conditions"),
    )),
    TableSpec("table3", "3", "DrivingStereo-like rain / fog, zero-shot from nuScenes-like models, single-frame",
              "drivingstereo", ("rain", "fog"), (
                  RowSpec("Manydepth (day model)", _NU, "day", "single"),
                  RowSpec("Manydepth + md4all (sa-ld)", _NU, "sa-ld", "single", MANYDEPTH_MD4ALL),
                  RowSpec("Ours-Single (ra-full)", _NU, "ra-full", "single", "Ours-Single"),
              ), (
        Claim("Ours-Single (ra-full)", "Manydepth + md4all (sa-ld)", ("rain", "fog"), "adverse conditions"),
    )),
    TableSpec("table4", "4", "Ablation, nuScenes-like test, multi-frame (night / rain)", _NU, ("night", "rain"), (
        RowSpec("SA", _NU, "sa-ld", "multi", "SA"),
        RowSpec("SA+L_feat", _NU, "sa-feat", "multi", "SA+L_feat"),
        RowSpec("SA+L_cv", _NU, "sa-cv", "multi", "SA+L_cv"),
        RowSpec("SA+L_cv+RA", _NU, "ra-plain", "multi", "SA+L_cv+RA"),
        RowSpec("SA+L_cv+RA+CR", _NU, "ra-cr", "multi", "SA+L_cv+RA+CR"),
        RowSpec("SA+L_cv+RA+CR+L_KL", _NU, "ra-full", "multi", "SA+L_cv+RA+CR+L_KL"),
    ), (
        Claim("SA+L_cv+RA+CR+L_KL", "SA", ("night", "rain"), "adverse conditions"),
    )),
    TableSpec("tableS1", "S1", "Supplement: GAN vs structure prior, nuScenes-like test, multi-frame", _NU,
              ("day", "night", "rain"), (
                  RowSpec("GAN (ra-gan)", _NU, "ra-gan", "multi", "GAN"),
                  RowSpec("Structure Prior (ra-full)", _NU, "ra-full", "multi", "Structure Prior"),
              ), (
        Claim("Structure Prior (ra-full)", "GAN (ra-gan)", ("night", "rain"), "adverse conditions"),
    )),
)
