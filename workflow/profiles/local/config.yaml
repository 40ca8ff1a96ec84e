# Local profile: `snakemake --workflow-profile workflow/profiles/local tables`.
# Training rules ask for all cores and one `gpu` resource, so two trainings never share a machine or GPU.
cores: 2
resources:
  - gpu=1
printshellcmds: true
rerun-incomplete: true
rerun-triggers: [params, input, software-env, code]   # by content, not file times (see profiles/default)
keep-going: false
