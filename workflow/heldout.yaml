# Held out from every choice of issue 15's warm start and SCC weight: the three built-in phantoms the fast preset was
# not tuned on, on a sweep of another seed (other corruption and tracking noise), at 1 mm tracking noise, 2 learner
# seeds:
#   snakemake -s workflow/Snakefile -j 2 --configfile workflow/heldout.yaml --profile workflow/profiles/local
# Keys not given here are config.yaml's.
out: out/heldout
phantoms: [hip, ellipsoid, sphere]
sweep_seeds: [2]
tracking_noise_mm: [1.0]
methods:
  - "fast=-preset fast"
  - "fast_warm=-preset fast -warm_start 400"
  - "fast_warm_scc0.0025=-preset fast -warm_start 400 -lambda_scc 0.0025"
ablation_methods: []
learner_seeds: [2024, 1]
