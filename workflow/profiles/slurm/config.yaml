# snakemake --profile workflow/profiles/slurm -s workflow/Snakefile: each cell a Slurm job (Snakemake's own executor,
# --slurm, 7.19+). Set the partition / account for your cluster; the tools must be built where the jobs run.
slurm: true
jobs: 200
keep-going: true
rerun-incomplete: true
latency-wait: 60
default-resources:
  - slurm_partition=main
  - runtime=120
  - mem_mb=4000
  - cpus_per_task=1
