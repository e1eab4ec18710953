# Volumetric against boundary-only input, and a finer voxel grid (the paper's Table V: 0.5 mm for the EM tracker,
# 0.1 optical, 0.2 carotid), on the small_network preset at 1 mm tracking noise, 2 learner seeds:
#   snakemake -s workflow/Snakefile -j 2 --configfile workflow/inputs.yaml --profile workflow/profiles/local
# Keys not given here are config.yaml's. Its output is in docs/experiments.md.
out: out/inputs
tracking_noise_mm: [1.0]
methods:
  - "small_network=-preset small_network"
  - "small_network_spc=-preset small_network -spc"
  - "small_network_g0.25=-preset small_network -grid 0.25"
  - "iso_g0.25=-method iso -grid 0.25"
ablation_methods: []
learner_seeds: [2024, 1]  # two: the spread, not the 4-seed study of the ablation
