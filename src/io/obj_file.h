// Internal (VTK types): Wavefront OBJ meshes, checked before VTK's reader sees them (it crashes on a face whose texture
// or normal index has no vt / vn line and on an empty index, and takes "nan" and words as numbers).
#pragma once

#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include <string>

namespace pcl_neural_sdf
{
namespace detail
{
/** Every vertex three finite numbers, every face index (1-based, negative = relative) within the vertices, the faces in
  * one index form. Walks the file without allocating beyond its size; throws std::runtime_error "<path>: <problem>". */
void checkObjFile (const std::string &path);
/** checkObjFile, then VTK's reader (its messages suppressed). */
vtkSmartPointer<vtkPolyData> readObjFile (const std::string &path);
} // namespace detail
} // namespace pcl_neural_sdf
