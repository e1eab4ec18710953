#include "mesh/vtk_poly_data.h"

#include <pcl/conversions.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <vtkCellArray.h>
#include <vtkIdList.h>
#include <vtkPoints.h>

#include <vector>

namespace pcl_neural_sdf
{
namespace detail
{
vtkSmartPointer<vtkPolyData>
toVtkPolyData (const pcl::PolygonMesh &mesh)
{
  return toVtkPolyData (TriangleMesh::fromPolygonMesh (mesh));
}

vtkSmartPointer<vtkPolyData>
toVtkPolyData (const TriangleMesh &mesh)
{
  auto pts = vtkSmartPointer<vtkPoints>::New ();
  pts->SetDataTypeToDouble ();
  for (const auto &p : mesh.vertices)
    pts->InsertNextPoint (p.x, p.y, p.z);
  auto cells = vtkSmartPointer<vtkCellArray>::New ();
  for (const auto &f : mesh.faces)
  {
    const vtkIdType ids[3] = {vtkIdType (f[0]), vtkIdType (f[1]), vtkIdType (f[2])};
    cells->InsertNextCell (3, ids);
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

} // namespace detail
} // namespace pcl_neural_sdf
