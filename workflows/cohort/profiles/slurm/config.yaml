# A sample Snakemake profile for SLURM (needs `pip install snakemake-executor-plugin-slurm`).
# Each `fascicle run` becomes one SLURM job with the rule's threads and memory.
executor: slurm
jobs: 100
latency-wait: 60
retries: 1
default-resources:
  slurm_partition: "normal"
  runtime: 60
  mem_mb: 4000
set-threads:
  run: 4
