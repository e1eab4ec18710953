// Internal (VTK types): mesh files as VTK poly data (our PLY and legacy-VTK readers, VTK's for STL and OBJ).
#pragma once

#include "mesh/vtk_messages.h"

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

/** A VTK poly-data reader (vtkSTLReader, vtkOBJReader) run on a file already checked, its messages suppressed. */
template <typename Reader>
vtkSmartPointer<vtkPolyData>
readWithVtk (const std::string &path)
{
  auto reader = vtkSmartPointer<Reader>::New ();
  reader->SetFileName (path.c_str ());
  {
    QuietReaders quiet;
    reader->Update ();
  }
  return vtkPolyData::SafeDownCast (reader->GetOutputDataObject (0));
}
} // namespace detail
} // namespace pcl_neural_sdf
