# SCC's weight in point spacings (-lambda_scc_spacing c: lambda_scc = c x the training points'
# median spacing / the extent, docs/method.md "SCC's weight and the object's size") against the small_network preset's fixed
# weight, on all six phantoms at 1 mm tracking noise; "_all" trains on every voxel (no downsampling to 20 000):
#   snakemake -s workflow/Snakefile -j 2 --configfile workflow/scc_spacing.yaml --profile workflow/profiles/local
# Keys not given here are config.yaml's. Its own out dir (another phantom list in a shared one re-simulates).
out: out/scc_spacing
phantoms: [vertebra, torus, carotid, atlas, sacrum, scapula]
tracking_noise_mm: [1.0]
methods:
  - "small_network=-preset small_network"
  - "small_network_lsp0.44=-preset small_network -lambda_scc_spacing 0.44"
  - "small_network_lsp0.3_all=-preset small_network -lambda_scc_spacing 0.3 -downsample_limit 2000000"
  - "small_network_lsp0.44_all=-preset small_network -lambda_scc_spacing 0.44 -downsample_limit 2000000"
  - "small_network_lsp0.6_all=-preset small_network -lambda_scc_spacing 0.6 -downsample_limit 2000000"
ablation_methods: []
learner_seeds: [2024, 1]
