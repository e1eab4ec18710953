# The outward bias: which setting of the fast preset moves the volume error (fast: +9 … +27 % at
# 1 mm tracking noise). One knob at a time, the three phantoms at 1 mm, 2 learner seeds:
#   snakemake -s workflow/Snakefile -j 2 --configfile workflow/bias.yaml --profile workflow/profiles/local
# Keys not given here are config.yaml's; it shares out/inputs with inputs.yaml (the same datasets and fast cells).
out: out/inputs
tracking_noise_mm: [1.0]
methods:
  - "fast=-preset fast"
  - "fast_scc0.0025=-preset fast -lambda_scc 0.0025"
  - "fast_scc0.02=-preset fast -lambda_scc 0.02"
  - "fast_sigma0.5=-preset fast -sigma_scale 0.5"
  - "fast_knn10=-preset fast -knn 10"
  - "fast_res384=-preset fast -resolution 384"
ablation_methods: []
learner_seeds: [2024, 1]
