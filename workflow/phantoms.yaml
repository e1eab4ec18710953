# The phantoms the defaults were not chosen on — atlas (genus 3, 3 mm arches), sacrum (127 mm,
# genus 8), scapula (133 mm, a 2 mm blade) — with the main methods at 1 mm tracking noise, 4 learner seeds:
#   snakemake -s workflow/Snakefile -j 2 --configfile workflow/phantoms.yaml --profile workflow/profiles/local
# Keys not given here are config.yaml's. Its output is in docs/changelog.md ("Phantoms the defaults were not tuned on").
out: out/phantoms            # with warm_start.yaml
phantoms: [atlas, sacrum, scapula]
tracking_noise_mm: [1.0]
ablation_methods: []
