#pragma once

#include <pcl_neural_sdf/mesh/triangle_mesh.h>

#include <pcl/PolygonMesh.h>

#include <cstddef>
#include <vector>

namespace pcl_neural_sdf
{
/** Connected components through shared vertices: a label 0…count−1 per vertex a face uses (numbered in vertex
  * order), −1 for the vertices no face uses. Weld first (weldMesh) for components that touch at equal positions. */
std::vector<long> componentLabels (const TriangleMesh &mesh, std::size_t &count);

/** The `count` largest connected components (by faces; faces connect through shared vertices after welding within
  * `weld_tolerance`) as one welded mesh; ties keep the component met first. For evaluating a reconstruction's main
  * surface apart from the small pieces and inner shells a learner can leave. Throws like TriangleMesh::fromPolygonMesh. */
pcl::PolygonMesh largestComponents (const pcl::PolygonMesh &mesh, std::size_t count = 1, double weld_tolerance = 0.0);
} // namespace pcl_neural_sdf
