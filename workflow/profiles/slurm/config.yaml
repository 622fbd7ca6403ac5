# Snakemake profile for a SLURM cluster (snakemake-executor-plugin-slurm): one cluster job per rule instance.
# Adjust the partition and account to your site; see README "A lab archive on a cluster".
executor: slurm
jobs: 200
latency-wait: 60
retries: 1
default-resources:
  slurm_partition: "compute"
  slurm_account: ""
  runtime: 30          # minutes
  mem_mb: 4000
  cpus_per_task: 1
set-resources:
  scale:
    runtime: 30
  dynamics:
    runtime: 30
  experiment:
    runtime: 120
    cpus_per_task: 2
  report:
    runtime: 30
    mem_mb: 8000
