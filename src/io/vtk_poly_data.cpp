#include "io/vtk_poly_data.h"

#include <pcl_neural_sdf/io/atomic_file.h>
#include <pcl_neural_sdf/io/mesh_file_check.h>
#include <pcl_neural_sdf/io/mesh_io.h>
#include <pcl_neural_sdf/io/vtk_messages.h>

#include <pcl/conversions.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <vtkAlgorithm.h>
#include <vtkCellArray.h>
#include <vtkIdList.h>
#include <vtkOBJReader.h>
#include <vtkPLYReader.h>
#include <vtkPoints.h>
#include <vtkSTLReader.h>

#include <fstream>
#include <stdexcept>
#include <vector>

namespace pcl_neural_sdf
{
namespace detail
{
vtkSmartPointer<vtkPolyData>
toVtkPolyData (const pcl::PolygonMesh &mesh)
{
  pcl::PointCloud<pcl::PointXYZ> v;
  pcl::fromPCLPointCloud2 (mesh.cloud, v);
  auto pts = vtkSmartPointer<vtkPoints>::New ();
  pts->SetDataTypeToDouble ();
  for (const auto &p : v)
    pts->InsertNextPoint (p.x, p.y, p.z);
  auto cells = vtkSmartPointer<vtkCellArray>::New ();
  for (const auto &f : mesh.polygons)
  {
    std::vector<vtkIdType> ids (f.vertices.begin (), f.vertices.end ());
    cells->InsertNextCell (vtkIdType (ids.size ()), ids.data ());
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New ();
  poly->SetPoints (pts);
  poly->SetPolys (cells);
  return poly;
}

pcl::PolygonMesh
toPolygonMesh (vtkPolyData *poly)
{
  pcl::PolygonMesh mesh;
  pcl::PointCloud<pcl::PointXYZ> cloud;
  const vtkIdType n = poly && poly->GetPoints () ? poly->GetNumberOfPoints () : 0;
  cloud.resize (std::size_t (n));
  for (vtkIdType i = 0; i < n; ++i)
  {
    double p[3];
    poly->GetPoint (i, p);
    cloud[std::size_t (i)] = pcl::PointXYZ (float (p[0]), float (p[1]), float (p[2]));
  }
  if (n > 0)  // (PCL's conversion takes &cloud[0])
    pcl::toPCLPointCloud2 (cloud, mesh.cloud);
  if (!poly || !poly->GetPolys ())
    return mesh;
  auto ids = vtkSmartPointer<vtkIdList>::New ();
  vtkCellArray *polys = poly->GetPolys ();
  mesh.polygons.reserve (std::size_t (polys->GetNumberOfCells ()));
  for (polys->InitTraversal (); polys->GetNextCell (ids);)
  {
    pcl::Vertices f;
    f.vertices.reserve (std::size_t (ids->GetNumberOfIds ()));
    for (vtkIdType k = 0; k < ids->GetNumberOfIds (); ++k)
      f.vertices.push_back (static_cast<pcl::index_t> (ids->GetId (k)));
    mesh.polygons.push_back (std::move (f));
  }
  return mesh;
}

vtkSmartPointer<vtkPolyData>
readPolyDataFile (const std::string &path)
{
  if (!std::ifstream (path))
    throw std::runtime_error (path + ": cannot open for reading");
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
