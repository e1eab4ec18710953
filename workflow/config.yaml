# The experiment matrix: datasets × methods × learner seeds → one JSON per cell → results.csv / results.md.
# Run from the repository root:  snakemake -s workflow/Snakefile -j 2 --profile workflow/profiles/local
# Edit a copy and pass it with --configfile to run another matrix; finished cells are kept (delete `out` to redo).
build: build                # where the pcl_* tools are (scripts/build.sh)
out: out/workflow           # every cell's files and the tables
threads_per_cell: 1         # learner threads per cell; snakemake -j N runs N / this cells at once

# Simulated datasets: phantoms (built-in names, or name=path/to/closed_mesh.ply) × sweep seeds × tracking noise (mm),
# the simulator's corruption preset (none | mild | default) for the rest.
phantoms: [vertebra, torus, carotid]
sweep_seeds: [1]
tracking_noise_mm: [0.5, 1.0, 2.0]
corruption: default
# Real datasets: a tracked sequence of segmentation masks, its PLUS config and a reference surface in the same frame
# (without `truth` its own masks judge the mesh: the Dice of the resliced contours, topology, area, volume). The PLUS
# sequences in ../shared/data/plus are B-mode images, not masks: the tools refuse them (segment them first). E.g.
# real:
#   spine: {sequence: spine_masks.igs.mha, config: spine_config.xml, truth: spine.stl}
real: {}

# Methods: "label=pcl_us_reconstruct flags" (anything it takes: a preset, -spc for boundary-only input, -grid). A list,
# so a --configfile replaces it whole.
methods:
  - "small_network=-preset small_network"
  - "grid=-preset grid"
  - "iso=-method iso"
learner_seeds: [2024, 1, 2, 3]

# The ablation (the paper's Table III, on the small_network schedule) and the on-surface constraint's formulations
# (docs/method.md), run on the simulated datasets at ablation_noise_mm only (and on the real ones). A label
# also in `methods` (small_network = pull + SCC) is not run twice. Not here because they give the same meshes as a row above:
# the reference discriminator (-disc_init reference; saturated, its gradient ~1e-22) with or without SCC is small_network /
# neural_pull bit for bit. Other axes as method lines, e.g. "small_network_spc=-preset small_network -spc" (boundary-only input),
# "small_network_g0.3=-preset small_network -grid 0.3" (Table V's grid sizes), "funsr=-preset funsr" (the 15000-step reference: over
# an hour a cell on 2 cores; run it with --profile workflow/profiles/slurm).
ablation_noise_mm: [1.0]
ablation_methods:
  - "neural_pull=-preset small_network -no_scc"
  - "small_network=-preset small_network"
  - "adl_projected=-preset small_network -adl -disc_init default -adl_samples projected"
  - "adl_boundary=-preset small_network -adl -disc_init default -adl_samples boundary"
  - "adl_hinge=-preset small_network -adl -adl_samples boundary -adl_loss hinge"
  - "adl_boundary_alone=-preset small_network -no_scc -adl -disc_init default -adl_samples boundary"

# Evaluation of each mesh against the truth (pcl_mesh_distance) and, with contour_overlap, the Dice of its resliced
# contours against the masks (pcl_contour_overlap; sequences only).
distance_samples: 100000
distance_repeats: 3
contour_overlap: true
