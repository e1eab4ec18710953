# The network's warm start (-warm_start N: N steps fitting it to the occupancy's signed distance before the
# pull loss, docs/method.md) against the small_network preset's sphere start, on the three tuning phantoms and the three added
# at 1 mm tracking noise, 4 learner seeds (add "small_network_warm_scc0.0025=-preset small_network -warm_start 400
# -lambda_scc 0.0025" for the combination with half SCC, docs/changelog.md):
#   snakemake -s workflow/Snakefile -j 2 --configfile workflow/warm_start.yaml --profile workflow/profiles/local
# Keys not given here are config.yaml's; it shares out/phantoms (datasets, small_network cells) with phantoms.yaml.
out: out/phantoms
phantoms: [vertebra, torus, carotid, atlas, sacrum, scapula]
tracking_noise_mm: [1.0]
methods:
  - "small_network=-preset small_network"
  - "small_network_warm=-preset small_network -warm_start 400"
ablation_methods: []
