# SLURM profile (Snakemake >= 8 with `pip install -e '.[cluster]'`, i.e. snakemake-executor-plugin-slurm):
#   snakemake --workflow-profile workflow/profiles/slurm tables
# Edit the account and partitions for your cluster. Training rules get one GPU each; set train.devices in
# params.yaml (or params/nuscenes.yaml) and `gpu` below together to train one run with DDP over several GPUs.
executor: slurm
jobs: 32                      # jobs in the queue at once
latency-wait: 60              # seconds to wait for outputs on a shared filesystem
restart-times: 1              # requeue a failed job once (training resumes from its last checkpoint)
rerun-incomplete: true
rerun-triggers: [params, input, software-env, code]   # by content, not file times (see profiles/default)
printshellcmds: true
default-resources:
  slurm_account: "your-account"
  slurm_partition: "cpu"
  mem_mb: 16000
  runtime: 120                # minutes
  cpus_per_task: 4
set-resources:
  train_day:
    slurm_partition: "gpu"
    gpu: 1
    cpus_per_gpu: 12          # data loading workers
    mem_mb: 64000
    runtime: 1440
    tasks_per_gpu: 0          # do not let SLURM set --ntasks-per-gpu (clashes with torchrun)
  train_sa:
    slurm_partition: "gpu"
    gpu: 1
    cpus_per_gpu: 12
    mem_mb: 64000
    runtime: 1440
    tasks_per_gpu: 0
  train_ra:
    slurm_partition: "gpu"
    gpu: 1
    cpus_per_gpu: 12
    mem_mb: 64000
    runtime: 720
    tasks_per_gpu: 0
  evaluate:
    slurm_partition: "gpu"
    gpu: 1
    cpus_per_gpu: 8
    mem_mb: 32000
    runtime: 60
    tasks_per_gpu: 0
