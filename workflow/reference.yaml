# The 15000-step reference (preset funsr: the authors' network and schedule; preset paper: the paper's text, 20000
# steps) against the small_network preset, on the ablation's datasets: over an hour a cell on 2 cores, so meant for a cluster
# (each cell a Slurm job, 8 threads):
#   snakemake -s workflow/Snakefile --configfile workflow/reference.yaml --profile workflow/profiles/slurm
# Not run on this project's 2-core machines (docs/experiments.md). Keys not given here are config.yaml's.
out: out/reference
tracking_noise_mm: [1.0]
threads_per_cell: 8
methods:
  - "funsr=-preset funsr"
  - "paper=-preset paper"
  - "small_network=-preset small_network"
ablation_methods: []
