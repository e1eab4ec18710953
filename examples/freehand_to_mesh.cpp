// A C++ user's freehand path: tracked sequence of masks + calibration → mesh in mm → distance to a CAD model.
//   freehand_to_mesh SEQUENCE.igs.mha CONFIG.xml CAD.ply [OUT.ply] [PRESET: auto | small_network | funsr | neural_pull | iso | …]
#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/evaluation/surface_distance.h>
#include <pcl_neural_sdf/io/mesh_io.h>
#include <pcl_neural_sdf/reconstruction/freehand_reconstruction.h>

#include <cstdio>
#include <exception>

int
main (int argc, char **argv)
{
  if (argc < 4)
  {
    std::fprintf (stderr, "usage: %s sequence.igs.mha config.xml cad.ply [out.ply] [preset]\n", argv[0]);
    return 1;
  }
  try
  {
    using namespace pcl_neural_sdf;
    auto options = FreehandReconstructionOptions::preset (argc > 5 ? argv[5] : "auto");
    options.input.config_file = argv[2];  // Image→Probe of the PLUS config
    FreehandReconstruction reconstruction;
    reconstruction.setOptions (options);
    reconstruction.loadInput (argv[1]);  // Eq. 1 and the majority-vote voxel grid follow in reconstruct ()
    pcl::PolygonMesh mesh;
    reconstruction.reconstruct (mesh);  // in the tracker frame, mm
    if (argc > 4)
      saveMesh (argv[4], mesh);
    const SurfaceDistanceReport d = compareSurfaces (mesh, loadMesh (argv[3]));
    const MeshTopology t = computeMeshTopology (mesh);
    std::printf ("voxels %zu, CD-L1 %.3f mm, HD95 %.3f mm, Hausdorff %.3f mm, %zu component(s), genus %ld\n",
                 reconstruction.getReport ().voxels, d.mean.cd_l1, d.mean.hd95, d.mean.hausdorff, t.components, t.genus);
    return 0;
  }
  catch (const std::exception &e)
  {
    std::fprintf (stderr, "freehand_to_mesh: error: %s\n", e.what ());
    return 1;
  }
}
