#pragma once

#include <pcl/PolygonMesh.h>

#include <cstddef>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
/** Topology and size of a triangle mesh (SPEC §6). Vertices are welded first (within `weld_tolerance`),
  * degenerate triangles dropped. Per component i: χᵢ = Vᵢ − Eᵢ + Fᵢ = 2 − 2gᵢ − bᵢ. */
struct MeshTopology
{
  std::size_t vertices = 0, edges = 0, faces = 0;  ///< after welding (unreferenced vertices not counted)
  std::size_t welded_vertices = 0;                 ///< vertices merged into another
  std::size_t degenerate_faces = 0;                ///< dropped
  std::size_t components = 0;
  long euler_characteristic = 0;
  std::size_t boundary_edges = 0, boundary_loops = 0;
  std::size_t non_manifold_edges = 0, non_manifold_vertices = 0;
  long genus = 0;                                  ///< sum over components
  std::vector<long> component_genus;
  std::vector<std::size_t> component_faces;
  bool watertight = false;                         ///< no boundary and no non-manifold edge
  bool consistently_oriented = false;              ///< every interior edge used once in each direction
  double area = 0;
  double volume = 0;                               ///< signed enclosed volume (positive when oriented outward)

  std::string summary () const;
};

/** Merges vertices at identical positions (or within `tolerance`: same cell of a grid of that size), drops faces
  * that become degenerate and vertices no face uses. Throws like computeMeshTopology. */
pcl::PolygonMesh weldMesh (const pcl::PolygonMesh &mesh, double tolerance = 0.0, std::size_t *merged = nullptr,
                           std::size_t *degenerate = nullptr);

/** Throws std::invalid_argument on a non-triangle face, an out-of-range index or a non-finite vertex. */
MeshTopology computeMeshTopology (const pcl::PolygonMesh &mesh, double weld_tolerance = 0.0);

/** The `count` largest connected components (by faces; faces connect through shared vertices after welding within
  * `weld_tolerance`) as one welded mesh; ties keep the component met first. For evaluating a reconstruction's main
  * surface apart from the small pieces and inner shells a learner can leave. Throws like computeMeshTopology. */
pcl::PolygonMesh largestComponents (const pcl::PolygonMesh &mesh, std::size_t count = 1, double weld_tolerance = 0.0);

} // namespace pcl_neural_sdf
