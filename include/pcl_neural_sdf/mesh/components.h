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

/** Removes the connected components (through shared vertices) of a closed, oriented mesh that enclose less than
  * `min_volume` (|signed volume| by the divergence theorem, in the mesh's units cubed), and the vertices only they use.
  * Returns how many were removed; `faces_removed` (optional) gets their faces. Throws like TriangleMesh::fromPolygonMesh. */
std::size_t removeSmallComponents (pcl::PolygonMesh &mesh, double min_volume, std::size_t *faces_removed = nullptr);
} // namespace pcl_neural_sdf
