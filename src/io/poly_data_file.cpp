#include "io/poly_data_file.h"
#include "mesh/vtk_poly_data.h"

#include <pcl_neural_sdf/io/atomic_file.h>
#include <pcl_neural_sdf/io/file_read.h>
#include <pcl_neural_sdf/io/mesh_file_check.h>
#include <pcl_neural_sdf/io/mesh_io.h>
#include <pcl_neural_sdf/mesh/vtk_messages.h>

#include <vtkAlgorithm.h>
#include <vtkOBJReader.h>
#include <vtkPLYReader.h>
#include <vtkSTLReader.h>

#include <fstream>
#include <stdexcept>

namespace pcl_neural_sdf
{
namespace detail
{
vtkSmartPointer<vtkPolyData>
readPolyDataFile (const std::string &path)
{
  regularFileSize (path);
  const std::string ext = lowerExtension (path);
  vtkSmartPointer<vtkAlgorithm> reader;
  if (ext == ".ply")
  {
    auto r = vtkSmartPointer<vtkPLYReader>::New ();
    r->SetFileName (path.c_str ());
    reader = r;
  }
  else if (ext == ".stl")
  {
    auto r = vtkSmartPointer<vtkSTLReader>::New ();
    r->SetFileName (path.c_str ());
    reader = r;
  }
  else if (ext == ".obj")
  {
    auto r = vtkSmartPointer<vtkOBJReader>::New ();
    r->SetFileName (path.c_str ());
    reader = r;
  }
  else if (ext == ".vtk")
    return toVtkPolyData (readLegacyVtkMesh (path));  // VTK's legacy reader crashes on malformed sections
  else
    throw std::runtime_error (path + ": unsupported mesh format '" + ext + "' (use .ply, .stl, .obj or .vtk)");
  checkMeshFile (path);
  {
    QuietReaders quiet;
    reader->Update ();
  }
  vtkSmartPointer<vtkPolyData> poly = vtkPolyData::SafeDownCast (reader->GetOutputDataObject (0));
  if (!poly || poly->GetNumberOfPolys () == 0)
    throw std::runtime_error (path + ": cannot parse as a mesh (corrupt, or no faces)");
  return poly;
}
} // namespace detail
} // namespace pcl_neural_sdf
