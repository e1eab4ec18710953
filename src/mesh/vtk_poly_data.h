// Internal (VTK types): pcl::PolygonMesh ⇄ vtkPolyData.
#pragma once

#include <pcl_neural_sdf/mesh/triangle_mesh.h>

#include <pcl/PolygonMesh.h>

#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

namespace pcl_neural_sdf
{
namespace detail
{
/** Points (as double) and triangles of `mesh`, in its units and frame. Throws like TriangleMesh::fromPolygonMesh. */
vtkSmartPointer<vtkPolyData> toVtkPolyData (const pcl::PolygonMesh &mesh);
vtkSmartPointer<vtkPolyData> toVtkPolyData (const TriangleMesh &mesh);

/** The points (x, y, z as float) and polygons of `poly` (its lines, strips and vertices are not copied). Written here
  * rather than PCL's pcl::io::vtk2mesh, which frees with `delete` what it allocated with malloc (ASan:
  * alloc-dealloc-mismatch, PCL 1.13). */
pcl::PolygonMesh toPolygonMesh (vtkPolyData *poly);
} // namespace detail
} // namespace pcl_neural_sdf
