#include <pcl_neural_sdf/surface/neural_implicit_surface.h>
#include <pcl_neural_sdf/surface/impl/neural_implicit_surface.hpp>

#include <pcl/point_types.h>

namespace pcl_neural_sdf
{
void
meshField (const NeuralSdfField &field, const NeuralSdfOptions &options, pcl::PolygonMesh &mesh,
           SdfMesher::Report *report)
{
  if (field.empty ())
    throw ReconstructionError ("cannot mesh an empty field");
  const UnitBoxNormalisation &n = field.normalisation ();
  const double pad = options.padding * (n.box_max - n.box_min).maxCoeff ();
  const Eigen::Vector3d lo = n.pointToNormalised (n.box_min - Eigen::Vector3d::Constant (pad));
  const Eigen::Vector3d hi = n.pointToNormalised (n.box_max + Eigen::Vector3d::Constant (pad));
  SdfMesher mesher;
  mesher.setResolution (options.resolution);
  mesher.setIsoLevel (options.iso_level / n.scale);
  mesher.setBandFactor (options.band_factor);
  mesher.setCloseAtBoundary (options.close_at_boundary);
  mesher.setFillCavities (options.fill_cavities);
  mesher.setOutputTransform (n.scale, n.centre);
  mesher.extract ([&field] (const float *xyz, std::size_t m, float *out) { field.evaluateNormalised (xyz, m, out); },
                  lo, hi, mesh, report);
  if (mesh.polygons.empty ())
    throw ReconstructionError ("no surface at iso-level " + std::to_string (options.iso_level) +
                               ": the field does not cross it inside the padded bounding box");
}
} // namespace pcl_neural_sdf

PCL_INSTANTIATE_NeuralImplicitSurface (pcl::PointXYZ)
PCL_INSTANTIATE_NeuralImplicitSurface (pcl::PointXYZI)
PCL_INSTANTIATE_NeuralImplicitSurface (pcl::PointNormal)
