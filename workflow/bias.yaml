# The outward bias: which setting of the small_network preset moves the volume error (small_network: +9 … +27 % at
# 1 mm tracking noise). One knob at a time, the three phantoms at 1 mm, 2 learner seeds:
#   snakemake -s workflow/Snakefile -j 2 --configfile workflow/bias.yaml --profile workflow/profiles/local
# Keys not given here are config.yaml's; it shares out/inputs with inputs.yaml (the same datasets and small_network cells).
out: out/inputs
tracking_noise_mm: [1.0]
methods:
  - "small_network=-preset small_network"
  - "small_network_scc0.0025=-preset small_network -lambda_scc 0.0025"
  - "small_network_scc0.02=-preset small_network -lambda_scc 0.02"
  - "small_network_sigma0.5=-preset small_network -sigma_scale 0.5"
  - "small_network_knn10=-preset small_network -knn 10"
  - "small_network_res384=-preset small_network -resolution 384"
ablation_methods: []
learner_seeds: [2024, 1]
