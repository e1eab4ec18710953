// Internal (VTK types): VTK's mesh readers behind the structure checks.
#pragma once

#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include <string>

namespace pcl_neural_sdf
{
namespace detail
{
/** .ply, .stl or .obj through VTK's reader for the extension after checkMeshFile; .vtk by readLegacyVtkMesh. Throws
  * std::runtime_error "<path>: <problem>" on a missing, unsupported or malformed file. VTK's own messages are
  * suppressed. */
vtkSmartPointer<vtkPolyData> readPolyDataFile (const std::string &path);
} // namespace detail
} // namespace pcl_neural_sdf
