#include "io/poly_data_file.h"
#include "mesh/vtk_poly_data.h"

#include <pcl_neural_sdf/io/atomic_file.h>
#include <pcl_neural_sdf/io/file_read.h>
#include <pcl_neural_sdf/io/mesh_io.h>
#include <pcl_neural_sdf/io/ply_file.h>
#include "io/obj_file.h"
#include "io/stl_file.h"

#include <vtkCellArray.h>
#include <vtkPoints.h>

#include <fstream>
#include <stdexcept>
#include <vector>

namespace pcl_neural_sdf
{
namespace detail
{
namespace
{
/** Our PLY reader's vertices and faces as VTK poly data (float points and polygons, as VTK's PLY reader made them). */
vtkSmartPointer<vtkPolyData>
plyPolyData (const std::string &path)
{
  const PlyData ply = readPlyFile (path);
  auto points = vtkSmartPointer<vtkPoints>::New ();
  points->SetDataTypeToFloat ();
  points->SetNumberOfPoints (vtkIdType (ply.vertices.size ()));
  for (std::size_t i = 0; i < ply.vertices.size (); ++i)
    points->SetPoint (vtkIdType (i), ply.vertices[i][0], ply.vertices[i][1], ply.vertices[i][2]);
  auto polys = vtkSmartPointer<vtkCellArray>::New ();
  std::vector<vtkIdType> ids;
  for (const auto &f : ply.faces)
  {
    ids.assign (f.begin (), f.end ());
    polys->InsertNextCell (vtkIdType (ids.size ()), ids.data ());
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New ();
  poly->SetPoints (points);
  poly->SetPolys (polys);
  return poly;
}
} // namespace

vtkSmartPointer<vtkPolyData>
readPolyDataFile (const std::string &path)
{
  regularFileSize (path);
  const std::string ext = lowerExtension (path);
  vtkSmartPointer<vtkPolyData> poly;
  if (ext == ".ply")
    poly = plyPolyData (path);
  else if (ext == ".stl")
    poly = readStlFile (path);
  else if (ext == ".obj")
    poly = readObjFile (path);
  else if (ext == ".vtk")
    return toVtkPolyData (readLegacyVtkMesh (path));  // VTK's legacy reader crashes on malformed sections
  else
    throw std::runtime_error (path + ": unsupported mesh format '" + ext + "' (use .ply, .stl, .obj or .vtk)");
  if (!poly || poly->GetNumberOfPolys () == 0)
    throw std::runtime_error (path + ": cannot parse as a mesh (corrupt, or no faces)");
  return poly;
}
} // namespace detail
} // namespace pcl_neural_sdf
