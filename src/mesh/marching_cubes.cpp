#include "mesh/marching_cubes.h"

#include <pcl_neural_sdf/mesh/weld.h>

#include <pcl/conversions.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <vtkCellArray.h>
#include <vtkCleanPolyData.h>
#include <vtkFlyingEdges3D.h>
#include <vtkFloatArray.h>
#include <vtkIdList.h>
#include <vtkImageData.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include <vector>

namespace pcl_neural_sdf
{
namespace
{
/** VTK's flying edges of the volume (its output points: float). */
vtkSmartPointer<vtkFlyingEdges3D>
flyingEdges (const std::vector<float> &values, const int dims[3], const Eigen::Vector3d &origin, double spacing, double iso)
{
  auto image = vtkSmartPointer<vtkImageData>::New ();
  image->SetDimensions (dims[0], dims[1], dims[2]);
  image->SetSpacing (spacing, spacing, spacing);
  image->SetOrigin (origin.x (), origin.y (), origin.z ());
  auto scalars = vtkSmartPointer<vtkFloatArray>::New ();
  scalars->SetNumberOfComponents (1);
  // VTK wants a mutable pointer; the filters only read their input.
  scalars->SetArray (const_cast<float *> (values.data ()), static_cast<vtkIdType> (values.size ()), 1 /* do not free */);
  scalars->SetName ("values");
  image->GetPointData ()->SetScalars (scalars);

  auto mc = vtkSmartPointer<vtkFlyingEdges3D>::New ();
  mc->SetInputData (image);
  mc->SetValue (0, iso);
  mc->ComputeNormalsOff ();
  mc->ComputeGradientsOff ();
  mc->ComputeScalarsOff ();
  return mc;
}
} // namespace

TriangleMesh
marchingCubesForCounts (const std::vector<float> &values, const int dims[3], const Eigen::Vector3d &origin,
                        double spacing, double iso)
{
  auto mc = flyingEdges (values, dims, origin, spacing, iso);
  mc->Update ();
  vtkPolyData *poly = mc->GetOutput ();
  TriangleMesh m;
  vtkPoints *pts = poly->GetPoints ();
  const vtkIdType npts = pts ? pts->GetNumberOfPoints () : 0;
  m.vertices.resize (std::size_t (npts));
  for (vtkIdType i = 0; i < npts; ++i)
  {
    double p[3];
    pts->GetPoint (i, p);  // as marchingCubes reads them, and rounds them to float
    m.vertices[std::size_t (i)] = pcl::PointXYZ (static_cast<float> (p[0]), static_cast<float> (p[1]), static_cast<float> (p[2]));
  }
  m.faces.reserve (std::size_t (poly->GetNumberOfPolys ()));
  auto ids = vtkSmartPointer<vtkIdList>::New ();
  vtkCellArray *cells = poly->GetPolys ();
  for (cells->InitTraversal (); cells->GetNextCell (ids);)
    if (ids->GetNumberOfIds () == 3)
      m.faces.push_back ({std::uint32_t (ids->GetId (0)), std::uint32_t (ids->GetId (1)), std::uint32_t (ids->GetId (2))});
  return weldMesh (m);
}

void
marchingCubes (const std::vector<float> &values, const int dims[3], const Eigen::Vector3d &origin, double spacing,
               double iso, double out_scale, const Eigen::Vector3d &out_offset, pcl::PolygonMesh &mesh)
{
  auto mc = flyingEdges (values, dims, origin, spacing, iso);
  auto clean = vtkSmartPointer<vtkCleanPolyData>::New ();
  clean->SetInputConnection (mc->GetOutputPort ());
  clean->PointMergingOn ();
  clean->SetTolerance (0.0);
  clean->ConvertPolysToLinesOff ();
  clean->ConvertLinesToPointsOff ();
  clean->ConvertStripsToPolysOff ();
  clean->Update ();
  vtkPolyData *poly = clean->GetOutput ();

  // Outward orientation: the signed volume of a closed, outward-oriented surface is positive.
  vtkPoints *pts = poly->GetPoints ();
  const vtkIdType npts = pts ? pts->GetNumberOfPoints () : 0;
  std::vector<Eigen::Vector3d> verts (npts);
  for (vtkIdType i = 0; i < npts; ++i)
    pts->GetPoint (i, verts[i].data ());
  std::vector<pcl::Vertices> polygons;
  polygons.reserve (poly->GetNumberOfPolys ());
  double volume6 = 0;
  auto ids = vtkSmartPointer<vtkIdList>::New ();
  vtkCellArray *cells = poly->GetPolys ();
  for (cells->InitTraversal (); cells->GetNextCell (ids);)
  {
    if (ids->GetNumberOfIds () != 3)
      continue;
    pcl::Vertices tri;
    tri.vertices = {static_cast<pcl::index_t> (ids->GetId (0)), static_cast<pcl::index_t> (ids->GetId (1)),
                    static_cast<pcl::index_t> (ids->GetId (2))};
    // Degenerate triangles add no volume; weldMesh below drops them.
    volume6 += verts[tri.vertices[0]].dot (verts[tri.vertices[1]].cross (verts[tri.vertices[2]]));
    polygons.push_back (std::move (tri));
  }
  if (volume6 < 0)
    for (auto &t : polygons)
      std::swap (t.vertices[1], t.vertices[2]);

  pcl::PointCloud<pcl::PointXYZ> cloud;
  cloud.resize (npts);
  for (vtkIdType i = 0; i < npts; ++i)
  {
    const Eigen::Vector3d p = verts[i] * out_scale + out_offset;
    cloud[i] = pcl::PointXYZ (static_cast<float> (p.x ()), static_cast<float> (p.y ()), static_cast<float> (p.z ()));
  }
  pcl::toPCLPointCloud2 (cloud, mesh.cloud);
  mesh.polygons = std::move (polygons);
  // Distinct double vertices can round to the same float: weld those, so the mesh stays manifold and closed.
  mesh = weldMesh (mesh);
}
} // namespace pcl_neural_sdf
