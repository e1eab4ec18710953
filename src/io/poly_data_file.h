// Internal (VTK types): mesh files as VTK poly data (our PLY and legacy-VTK readers, VTK's for STL and OBJ).
#pragma once

#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include <string>

namespace pcl_neural_sdf
{
namespace detail
{
/** .ply by our reader (readPlyFile); .stl or .obj through VTK's reader after our checks (stl_file.h, obj_file.h); .vtk by readLegacyVtkMesh. Throws
  * std::runtime_error "<path>: <problem>" on a missing, unsupported or malformed file. VTK's own messages are
  * suppressed. */
vtkSmartPointer<vtkPolyData> readPolyDataFile (const std::string &path);
} // namespace detail
} // namespace pcl_neural_sdf
