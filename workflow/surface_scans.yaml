# The surface-scan matrix: shapes × densities × noise × sampling seeds (and a one-sided scan of each) × methods → one
# JSON per cell → surface_results.csv / surface_results.md. Run from the repository root:
#   snakemake -s workflow/surface_scans.smk -j 2 --profile workflow/profiles/local
#   snakemake -s workflow/surface_scans.smk --profile workflow/profiles/slurm --config 'methods=[...,"funsr=neural -preset funsr"]'
# Edit a copy and pass it with --configfile to run a smaller matrix; finished cells are kept.
build: build
out: out/surface_scans
threads_per_cell: 1

# Shapes: built-in phantoms (their truth mesh, marching cubes of the exact SDF at 0.25 mm) or name=path/closed_mesh.ply.
# vertebra (genus 1), torus (1), carotid (a Y), atlas (genus 3), bracket (a CAD part: flat faces, sharp edges, genus 2),
# plate (50 x 35 x 1.5 mm, sharp edges).
shapes: [vertebra, torus, carotid, atlas, bracket, plate]
points: [10000, 30000, 100000]     # area-uniform samples of the truth
noise_mm: [0.0, 0.1, 0.5]          # Gaussian, per axis
sample_seeds: [11, 12, 13, 14]
# One-sided scans: of view_points samples, those whose true normal faces +z (z > view_normal_z); scored on the part seen.
view_points: 30000
view_normal_z: 0.2

# Methods: "label=KIND flags", KIND one of neural (pcl_neural_surface on x y z only), neural_normals (given the true
# normals), poisson_true (pcl::Poisson depth 8, true normals), poisson_estimated (pcl::Poisson, normals from
# pcl::NormalEstimation, 20 neighbours). funsr (the 15000-step reference, an hour a cell on 2 cores) belongs on Slurm:
# add "funsr=neural -preset funsr" with --profile workflow/profiles/slurm.
methods:
  - "default=neural"
  - "default_normals=neural_normals"
  - "small_network=neural -preset small_network"
  - "poisson_true=poisson_true"
  - "poisson_estimated=poisson_estimated"
# Methods run only on the first sampling seed and the middle density (a slow method's single look).
single_seed_methods: [small_network]
distance_samples: 100000
