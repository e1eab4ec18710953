#include <pcl_neural_sdf/evaluation/mesh_alignment.h>
#include <pcl_neural_sdf/evaluation/surface_distance.h>
#include <pcl_neural_sdf/mesh/triangle_mesh.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>

namespace pcl_neural_sdf
{
MeshAlignment
alignMeshes (const pcl::PolygonMesh &source, const pcl::PolygonMesh &target, std::uint64_t seed, std::size_t samples,
             int max_iterations)
{
  auto cloud = [&] (const pcl::PolygonMesh &m) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr c (new pcl::PointCloud<pcl::PointXYZ>);
    const PointMatrix s = sampleSurface (m, samples, seed);
    for (Eigen::Index i = 0; i < s.rows (); ++i)
      c->push_back (pcl::PointXYZ (s (i, 0), s (i, 1), s (i, 2)));
    return c;
  };
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
  icp.setInputSource (cloud (source));
  icp.setInputTarget (cloud (target));
  icp.setMaximumIterations (max_iterations);
  pcl::PointCloud<pcl::PointXYZ> aligned;
  icp.align (aligned);
  MeshAlignment a;
  a.source_to_target = icp.getFinalTransformation ();
  a.converged = icp.hasConverged ();
  a.fitness = icp.getFitnessScore ();
  return a;
}

pcl::PolygonMesh
transformMesh (const pcl::PolygonMesh &mesh, const Eigen::Matrix4f &t)
{
  TriangleMesh m = TriangleMesh::fromPolygonMesh (mesh);
  for (auto &p : m.vertices)
    p.getVector3fMap () = (t * p.getVector4fMap ()).head<3> ();
  return m.toPolygonMesh (mesh.header);
}
} // namespace pcl_neural_sdf
