#include <pcl_neural_sdf/surface/neural_implicit_surface.h>
#include <pcl_neural_sdf/surface/impl/neural_implicit_surface.hpp>

#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>

namespace pcl_neural_sdf
{
int
meshingResolution (const MeshingOptions &o, double padded_extent)
{
  if (!(o.max_cell > 0) || !(padded_extent > 0))
    return o.resolution;
  const double cells = std::ceil (padded_extent / o.max_cell - 1e-9);
  return int (std::clamp (cells, double (o.resolution), std::max (double (o.resolution), 2048.0)));
}

void
meshField (const SdfField &field, const SdfOptions &options, pcl::PolygonMesh &mesh,
           SdfMesher::Report *report)
{
  if (field.empty ())
    throw ReconstructionError ("cannot mesh an empty field");
  const UnitBoxNormalisation &n = field.normalisation ();
  const double pad = options.meshing.padding * (n.box_max - n.box_min).maxCoeff ();
  const Eigen::Vector3d lo = n.pointToNormalised (n.box_min - Eigen::Vector3d::Constant (pad));
  const Eigen::Vector3d hi = n.pointToNormalised (n.box_max + Eigen::Vector3d::Constant (pad));
  SdfMesher mesher;
  mesher.setResolution (meshingResolution (options.meshing, (n.box_max - n.box_min).maxCoeff () + 2 * pad));
  mesher.setIsoLevel (options.meshing.iso_level / n.scale);
  mesher.setBandFactor (options.meshing.band_factor);
  mesher.setCloseAtBoundary (options.meshing.close_at_boundary);
  mesher.setFillCavities (options.meshing.fill_cavities);
  const double spacing_out = field.pointSpacing () * n.scale;  // the mesh comes out in input units
  if (options.meshing.min_piece_volume > 0 && spacing_out > 0)
    mesher.setMinPieceVolume (options.meshing.min_piece_volume * spacing_out * spacing_out * spacing_out);
  mesher.setOutputTransform (n.scale, n.centre);
  SdfMesher::Report rep;
  mesher.extract ([&field] (const float *xyz, std::size_t m, float *out) { field.evaluateNormalised (xyz, m, out); },
                  lo, hi, mesh, &rep);
  if (report)
    *report = rep;
  if (mesh.polygons.empty () && rep.pieces_removed > 0)
    throw ReconstructionError ("every piece of the surface encloses less than min_piece_volume (" +
                               std::to_string (options.meshing.min_piece_volume) + " point-spacing cubes)");
  if (mesh.polygons.empty ())
    throw ReconstructionError ("no surface at iso-level " + std::to_string (options.meshing.iso_level) +
                               ": the field does not cross it inside the padded bounding box");
}

MeshTrimReport
trimToData (const SdfField &field, const MeshingOptions &options, const PointMatrix &points, pcl::PolygonMesh &mesh)
{
  const double spacing = field.pointSpacing () * field.normalisation ().scale;
  if (options.trim == TrimMode::Off || !(spacing > 0) || mesh.polygons.empty ())
    return MeshTrimReport ();
  pcl::PolygonMesh trimmed = mesh;
  const MeshTrimReport rep = trimMeshToPoints (trimmed, points, options.trim_distance * spacing);
  const std::size_t faces = rep.faces_removed + rep.faces_kept;
  if (options.trim == TrimMode::Automatic && rep.faces_removed * 10 <= faces)
    return MeshTrimReport ();  // a closed scan's mesh: what little lies beyond the data bridges its gaps
  if (rep.faces_kept == 0)
    throw ReconstructionError ("no face of the surface lies within trim_distance (" +
                               std::to_string (options.trim_distance) + " point spacings) of the points");
  mesh = std::move (trimmed);
  return rep;
}

MeshProjectionReport
projectToData (const MeshingOptions &options, const TrainingReport &training, int threads, const PointMatrix &points,
               pcl::PolygonMesh &mesh)
{
  if (options.project == ProjectionMode::Off || (options.project == ProjectionMode::Automatic && !training.surfacePoints ()) ||
      mesh.polygons.empty ())
    return MeshProjectionReport ();
  MeshProjectionOptions o;
  o.confidence = options.project_confidence;
  o.max_radius = options.project_max_radius;
  o.threads = threads;
  try
  {
    return projectMeshOntoPoints (mesh, points, o);
  }
  catch (const std::invalid_argument &e)
  {
    throw ReconstructionError (e.what ());
  }
}
} // namespace pcl_neural_sdf

PCL_INSTANTIATE_NeuralImplicitSurface (pcl::PointXYZ)
PCL_INSTANTIATE_NeuralImplicitSurface (pcl::PointXYZI)
PCL_INSTANTIATE_NeuralImplicitSurface (pcl::PointNormal)
PCL_INSTANTIATE_NeuralImplicitSurface (pcl::PointXYZRGBNormal)
