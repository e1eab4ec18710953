# The warm start (-warm_start 400) with SCC's weight in point spacings (-lambda_scc_spacing 0.44), the
# combination measured in docs/changelog.md ("Cavities filled"), against the small_network
# preset on all six phantoms at 1 mm tracking noise, 4 learner seeds (cavities filled: the small_network preset's default):
#   snakemake -s workflow/Snakefile -j 2 --configfile workflow/warm_scc.yaml --profile workflow/profiles/local
# Keys not given here are config.yaml's; it shares out/phantoms (datasets, small_network cells) with phantoms.yaml.
out: out/phantoms
phantoms: [vertebra, torus, carotid, atlas, sacrum, scapula]
tracking_noise_mm: [1.0]
methods:
  - "small_network=-preset small_network"
  - "small_network_warm_lsp0.44=-preset small_network -warm_start 400 -lambda_scc_spacing 0.44"
ablation_methods: []
