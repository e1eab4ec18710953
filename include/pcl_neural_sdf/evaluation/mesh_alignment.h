#pragma once

#include <pcl/PolygonMesh.h>

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>

namespace pcl_neural_sdf
{
struct MeshAlignment
{
  Eigen::Matrix4f source_to_target = Eigen::Matrix4f::Identity ();
  bool converged = false;
  double fitness = 0;  ///< PCL's ICP fitness score: mean squared distance of the aligned samples, units²
};

/** Rigid ICP (pcl::IterativeClosestPoint) of `samples` area-uniform points of `source` (seeded) onto as many of
  * `target`: for comparing a reconstruction with a CAD model scanned in another frame. Throws std::invalid_argument
  * on meshes sampleSurface refuses. */
MeshAlignment alignMeshes (const pcl::PolygonMesh &source, const pcl::PolygonMesh &target, std::uint64_t seed = 1,
                           std::size_t samples = 20000, int max_iterations = 100);

/** Every vertex of `mesh` moved by the rigid (or any affine) transform `t`; faces unchanged. */
pcl::PolygonMesh transformMesh (const pcl::PolygonMesh &mesh, const Eigen::Matrix4f &t);
} // namespace pcl_neural_sdf
