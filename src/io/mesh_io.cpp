#include <pcl_neural_sdf/io/atomic_file.h>
#include <pcl_neural_sdf/io/mesh_io.h>
#include "io/poly_data_file.h"
#include "mesh/vtk_poly_data.h"

#include <pcl/conversions.h>
#include <pcl/io/obj_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/io/vtk_io.h>
#include <pcl/io/vtk_lib_io.h>  // savePolygonFileSTL
#include <pcl/point_types.h>

#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkPointData.h>
#include <vtkStringArray.h>
#include <vtkXMLPolyDataWriter.h>

#include <cctype>
#include <cmath>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace pcl_neural_sdf
{
pcl::PolygonMesh
loadMesh (const std::string &path)
{
  const pcl::PolygonMesh mesh = lowerExtension (path) == ".vtk" ? readLegacyVtkMesh (path)
                                                                : detail::toPolygonMesh (detail::readPolyDataFile (path));
  try
  {
    checkTriangleMesh (mesh);
  }
  catch (const std::exception &e)
  {
    throw std::runtime_error (path + ": " + e.what ());
  }
  return mesh;
}

namespace
{
/** Writes "SPACE=LPS" / "SPACE=RAS" where 3D Slicer's model reader looks for it. */
void
tagSpace (const std::string &file, const std::string &ext, const std::string &space)
{
  std::string upper = space;
  for (char &c : upper)
    c = char (std::toupper (static_cast<unsigned char> (c)));
  const std::string tag = "SPACE=" + upper;
  std::ifstream in (file, std::ios::binary);
  std::string data ((std::istreambuf_iterator<char> (in)), std::istreambuf_iterator<char> ());
  in.close ();
  if (ext == ".ply")
  {
    const std::size_t eol = data.find ('\n', data.find ("format "));
    if (eol == std::string::npos)
      throw std::runtime_error (file + ": no PLY format line to tag");
    data.insert (eol + 1, "comment " + tag + "\n");
  }
  else if (ext == ".vtk")  // the title is the second line
  {
    const std::size_t a = data.find ('\n'), b = a == std::string::npos ? a : data.find ('\n', a + 1);
    if (b == std::string::npos)
      throw std::runtime_error (file + ": no VTK title line to tag");
    data.replace (a + 1, b - a - 1, tag);
  }
  else if (ext == ".obj")
    data.insert (0, "# " + tag + "\n");
  else if (ext == ".stl" && data.size () >= 80)  // binary: the 80-byte header
  {
    std::string header = tag;
    header.resize (80, ' ');
    data.replace (0, 80, header);
  }
  std::ofstream out (file, std::ios::binary | std::ios::trunc);
  out.write (data.data (), std::streamsize (data.size ()));
  if (!out)
    throw std::runtime_error (file + ": cannot write the SPACE tag");
}
} // namespace

void
saveMesh (const std::string &path, const pcl::PolygonMesh &mesh, const std::string &space)
{
  const std::string ext = lowerExtension (path);
  if (ext != ".ply" && ext != ".stl" && ext != ".obj" && ext != ".vtk")
    throw std::runtime_error (path + ": unsupported mesh format '" + ext + "' (use .ply, .stl, .obj or .vtk)");
  if (mesh.polygons.empty () || mesh.cloud.width * mesh.cloud.height == 0)
    throw std::runtime_error (path + ": not written: the mesh is empty (no vertices or no faces)");
  writeAtomically (path, [&] (const std::string &tmp) {
    int rc = -1;
    if (ext == ".ply")
      rc = pcl::io::savePLYFileBinary (tmp, mesh);
    else if (ext == ".stl")
      rc = pcl::io::savePolygonFileSTL (tmp, mesh, true) ? 0 : -1;
    else if (ext == ".obj")
      rc = pcl::io::saveOBJFile (tmp, mesh);
    else
      rc = pcl::io::saveVTKFile (tmp, mesh);
    if (rc < 0)
      throw std::runtime_error (path + ": writing the mesh failed");
    if (!space.empty () && space != "none")
      tagSpace (tmp, ext, space);
    return true;
  });
}

void
writeMeshWithScalars (const std::string &path, const pcl::PolygonMesh &mesh, const Eigen::VectorXd &values,
                      const std::string &name, const std::string &space)
{
  if (lowerExtension (path) != ".vtp")
    throw std::runtime_error (path + ": a mesh with per-vertex values is written as .vtp");
  const TriangleMesh m = TriangleMesh::fromPolygonMesh (mesh);
  if (std::size_t (values.size ()) != m.vertices.size ())
    throw std::runtime_error (path + ": one value per vertex needed");
  auto poly = detail::toVtkPolyData (m);
  auto arr = vtkSmartPointer<vtkDoubleArray>::New ();
  arr->SetName (name.c_str ());
  for (Eigen::Index i = 0; i < values.size (); ++i)
    arr->InsertNextValue (values[i]);
  poly->GetPointData ()->SetScalars (arr);
  if (!space.empty () && space != "none")
  {
    std::string upper = space;
    for (char &c : upper)
      c = char (std::toupper (static_cast<unsigned char> (c)));
    auto tag = vtkSmartPointer<vtkStringArray>::New ();
    tag->SetName ("SPACE");
    tag->InsertNextValue (upper.c_str ());
    poly->GetFieldData ()->AddArray (tag);
  }
  writeAtomically (path, [&] (const std::string &tmp) {
    auto w = vtkSmartPointer<vtkXMLPolyDataWriter>::New ();
    w->SetFileName (tmp.c_str ());
    w->SetInputData (poly);
    return w->Write () == 1;
  });
}
} // namespace pcl_neural_sdf
