# Default profile: Snakemake reads it on every run of this workflow (also a plain `snakemake --cores 2 tables`).
# Rerun by content, not clocks: a job reruns when its params values, its input set, its command or its
# software environment changed, or when an upstream job reruns; never because a file is newer (after DVC
# restores an output from its cache every file time changes). A code edit therefore reruns nothing by itself:
# `snakemake --forcerun <rule>` (or add `mtime` here) after editing code; `dvc repro` notices it by hash.
rerun-triggers: [params, input, software-env, code]
rerun-incomplete: true        # a killed job's outputs are incomplete: rerun them, never trust them
printshellcmds: true
