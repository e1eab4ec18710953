#pragma once

#include <pcl_neural_sdf/mesh/point_matrix.h>
#include <pcl_neural_sdf/mesh/triangle_mesh.h>  // checkTriangleMesh

#include <pcl/PolygonMesh.h>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
/** Points uniformly distributed by area on a triangle mesh (seeded); a mesh without faces gives its vertices. */
PointMatrix sampleSurface (const pcl::PolygonMesh &mesh, std::size_t n, std::uint64_t seed);
PointMatrix sampleSurface (const TriangleMesh &mesh, std::size_t n, std::uint64_t seed);

/** Exact point-to-surface distances (closest point on any triangle; VTK's static cell locator). */
class PointToSurfaceDistance
{
public:
  explicit PointToSurfaceDistance (const pcl::PolygonMesh &mesh);
  explicit PointToSurfaceDistance (const TriangleMesh &mesh);
  ~PointToSurfaceDistance ();
  PointToSurfaceDistance (const PointToSurfaceDistance &) = delete;
  PointToSurfaceDistance &operator= (const PointToSurfaceDistance &) = delete;
  /** `upper_bounds` (optional, one per point): a distance known to be at least the answer — e.g. the distance to
    * the nearest sample of this surface — which narrows the search; the result stays exact. */
  Eigen::VectorXd distances (const PointMatrix &points, const Eigen::VectorXd *upper_bounds = nullptr) const;

  /** For each point (rows x y z): its closest point on the surface and the unit normal there: its triangle's, or where
    * the closest point is on an edge or a vertex the mean of the unit normals of the triangles that meet there (their
    * winding's orientation: outward on a closed, outward-oriented mesh), for point-to-plane fitting. Deterministic. */
  void closestPoints (const Eigen::MatrixX3d &points, Eigen::MatrixX3d &closest, Eigen::MatrixX3d &normals) const;

private:
  struct Impl;
  Impl *impl_;
};

/** The exact distance of each vertex of `mesh` to the surface of `reference` (what pictures colour by). */
Eigen::VectorXd vertexDistances (const pcl::PolygonMesh &mesh, const pcl::PolygonMesh &reference);

/** d(a, B) = min_b ‖a − b‖ over samples (kd-tree), both directions. */
struct SurfaceDistanceMetrics
{
  double cd_l1 = 0;        ///< ½(mean_a d(a,B) + mean_b d(b,A))
  double cd_l2 = 0;        ///< ½(mean d² + mean d²), mm²
  double cd_l2_root = 0;   ///< √cd_l2, mm
  double hausdorff = 0;    ///< max of both directed maxima
  double hd95 = 0;         ///< max of both directed 95th percentiles
  double aad = 0;          ///< mean over both directions of point-to-surface (triangle) distance
  double accuracy = 0;     ///< mean d(pred → gt)
  double completeness = 0; ///< mean d(gt → pred)
  /** The two directions of aad: exact point-to-triangle means, free of the samples' own spacing (d(a, B) over samples
    * of B is biased up by about their spacing: on a 3000 mm² surface, 0.08 mm at 10^5 samples, 0.13 at 5·10^4). */
  double accuracy_exact = 0;     ///< mean exact distance pred → gt surface
  double completeness_exact = 0; ///< mean exact distance gt → pred surface
};

struct SurfaceDistanceOptions
{
  std::size_t samples = 100000;  ///< points sampled on each mesh
  double keep_fraction = 0.8;    ///< the paper's protocol: keep a random 80 % of each side…
  int repeats = 5;               ///< …R times; mean ± std reported
  std::uint64_t seed = 1;
};

struct SurfaceDistanceReport
{
  SurfaceDistanceMetrics mean, stddev;  ///< over the repeats
  SurfaceDistanceMetrics full;          ///< on all samples
  Eigen::VectorXd pred_vertex_distance; ///< per vertex of `pred`: distance to the surface of `gt`
};

/** Throws std::invalid_argument on an empty mesh, a non-triangle face or a non-finite vertex. */
SurfaceDistanceReport compareSurfaces (const pcl::PolygonMesh &pred, const pcl::PolygonMesh &gt,
                                       const SurfaceDistanceOptions &options = SurfaceDistanceOptions ());

/** The metrics from two directed distance sets (and their point-to-surface counterparts). */
SurfaceDistanceMetrics metricsFromDistances (const Eigen::VectorXd &pred_to_gt, const Eigen::VectorXd &gt_to_pred,
                                             const Eigen::VectorXd &pred_to_gt_surface,
                                             const Eigen::VectorXd &gt_to_pred_surface);

} // namespace pcl_neural_sdf
