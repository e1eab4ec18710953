// Internal (VTK types): pcl::PolygonMesh ⇄ vtkPolyData, and VTK's mesh readers behind the structure checks.
#pragma once

#include <pcl/PolygonMesh.h>

#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include <string>

namespace pcl_neural_sdf
{
namespace detail
{
/** Points (as double) and polygons of `mesh`, in its units and frame. */
vtkSmartPointer<vtkPolyData> toVtkPolyData (const pcl::PolygonMesh &mesh);

/** The points (x, y, z as float) and polygons of `poly` (its lines, strips and vertices are not copied). Written here
  * rather than PCL's pcl::io::vtk2mesh, which frees with `delete` what it allocated with malloc (ASan:
  * alloc-dealloc-mismatch, PCL 1.13). */
pcl::PolygonMesh toPolygonMesh (vtkPolyData *poly);

/** .ply, .stl or .obj through VTK's reader for the extension after checkMeshFile; .vtk by readLegacyVtkMesh. Throws std::runtime_error
  * "<path>: <problem>" on a missing, unsupported or malformed file. VTK's own messages are suppressed. */
vtkSmartPointer<vtkPolyData> readPolyDataFile (const std::string &path);
} // namespace detail
} // namespace pcl_neural_sdf
