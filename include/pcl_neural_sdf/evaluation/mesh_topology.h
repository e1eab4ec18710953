#pragma once

#include <pcl_neural_sdf/mesh/components.h>  // largestComponents
#include <pcl_neural_sdf/mesh/weld.h>        // weldMesh

#include <pcl/PolygonMesh.h>

#include <cstddef>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
/** Topology and size of a triangle mesh. Vertices are welded first (within `weld_tolerance`),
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

/** Throws std::invalid_argument on a non-triangle face, an out-of-range index or a non-finite vertex. */
MeshTopology computeMeshTopology (const pcl::PolygonMesh &mesh, double weld_tolerance = 0.0);



} // namespace pcl_neural_sdf
