# Snakemake profile for a SLURM cluster (snakemake-executor-plugin-slurm).
#   snakemake --profile workflow/profiles/slurm
# Set your account and partition below (or pass --default-resources
# slurm_account=... slurm_partition=...). Per-rule runtime (minutes) and
# mem_mb come from the rules' `resources:`; override them here if needed.
executor: slurm
jobs: 100
latency-wait: 60
retries: 1
rerun-incomplete: true
printshellcmds: true
default-resources:
  slurm_account: "your_account"
  slurm_partition: "your_partition"
  runtime: 60
  mem_mb: 2000
  cpus_per_task: 1
set-resources:
  bench:
    runtime: 240
  simulate:
    runtime: 360
    mem_mb: 2000
  tracers:
    runtime: 240
