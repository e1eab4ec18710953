# The warm start (-warm_start 400) with SCC's weight in point spacings (-lambda_scc_spacing 0.44), the
# combination measured in docs/benchmarks.md ("The warm start with SCC in spacings"), against the fast
# preset on all six phantoms at 1 mm tracking noise, 4 learner seeds (cavities filled: the fast preset's default):
#   snakemake -s workflow/Snakefile -j 2 --configfile workflow/warm_scc.yaml --profile workflow/profiles/local
# Keys not given here are config.yaml's; it shares out/phantoms (datasets, fast cells) with phantoms.yaml.
out: out/phantoms
phantoms: [vertebra, torus, carotid, atlas, sacrum, scapula]
tracking_noise_mm: [1.0]
methods:
  - "fast=-preset fast"
  - "fast_warm_lsp0.44=-preset fast -warm_start 400 -lambda_scc_spacing 0.44"
ablation_methods: []
