// Internal (VTK types): STL meshes, ASCII or binary, checked before VTK's reader sees them (it allocates what a binary
// header claims).
#pragma once

#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include <string>

namespace pcl_neural_sdf
{
namespace detail
{
/** A binary STL's triangle count equal to what its size holds (ASCII decided as VTK decides); throws
  * std::runtime_error "<path>: <problem>". */
void checkStlFile (const std::string &path);
/** checkStlFile, then VTK's reader (its messages suppressed). */
vtkSmartPointer<vtkPolyData> readStlFile (const std::string &path);
} // namespace detail
} // namespace pcl_neural_sdf
