# The pose refinement matrix: every built-in phantom × 4 sweep seeds × tracking noise 0 / 0.5 / 1 / 2 mm, as one
# sweep, as three views, and as three views with an EM field's distortion (a smooth 1 mm / 0.5° error over the
# probe's position), each reconstructed with the poses as smoothed and refined with the surface.
#   snakemake -s workflow/Snakefile -j 2 --profile workflow/profiles/local --configfile workflow/pose_refinement.yaml
# 12 phantoms × 4 seeds × 4 noise levels × 3 variants × 4 methods: 2304 cells, about a day on 2 cores (the sacrum and
# scapula take most); trim `phantoms` and `sweep_seeds` to taste, or run it on Slurm (--profile workflow/profiles/slurm).
build: build
out: out/pose_refinement
threads_per_cell: 1
phantoms: [vertebra, carotid, torus, sphere, ellipsoid, hip, atlas, atlas_thin, sacrum, scapula, bracket, plate]
sweep_seeds: [1, 2, 3, 4]
tracking_noise_mm: [0, 0.5, 1.0, 2.0]
corruption: default
sweep_variants:
  one: ""
  views3: "-views 0:0,90:0,45:20"
  drift3: "-views 0:0,90:0,45:20 -tracking_drift_mm 1 -tracking_drift_deg 0.5"
real: {}
methods:
  - "grid=-refine_poses off"
  - "grid_refined=-refine_poses on"
  - "iso=-method iso -refine_poses off"
  - "iso_refined=-method iso -refine_poses on"
learner_seeds: [2024]
ablation_noise_mm: []
ablation_methods: []
distance_samples: 100000
distance_repeats: 1
contour_overlap: false
pictures: false
