// Triangle meshes from and to files, checked before and after the third-party readers.
#pragma once

#include <pcl_neural_sdf/mesh/triangle_mesh.h>  // checkTriangleMesh

#include <pcl/PolygonMesh.h>

#include <Eigen/Core>

#include <string>

namespace pcl_neural_sdf
{
/** .ply, .stl, .obj or .vtk (in the file's own units and frame, unchanged) → a triangle mesh. The file is checked
  * first (the per-format checks: no third-party reader sees a malformed file), then read by PCL/VTK, then checkTriangleMesh.
  * Throws std::runtime_error "<path>: <problem>" when it is missing, unsupported, malformed, empty, has non-triangle
  * faces or non-finite vertices. Readers' own console output is suppressed (QuietReaders). */
pcl::PolygonMesh loadMesh (const std::string &path);

/** A legacy VTK (.vtk) POLYDATA file, ASCII or BINARY, versions 2 to 5.1 (OFFSETS/CONNECTIVITY): its points and
  * polygons (VERTICES, LINES and TRIANGLE_STRIPS are checked and skipped; POINT_DATA / CELL_DATA attributes are not
  * read). Our own reader: VTK 9.1's crashes on short or non-numeric sections. Every count is checked against the file
  * before anything is reserved, every index against the points. Throws std::runtime_error "<path>: <problem>". */
pcl::PolygonMesh readLegacyVtkMesh (const std::string &path);

/** Writes .ply (binary), .stl (binary), .obj or .vtk by the extension, atomically (writeAtomically). `space` "lps" or
  * "ras" tags the file with the frame its coordinates are in, as 3D Slicer reads it ("SPACE=LPS" in the PLY comments,
  * the VTK title, the OBJ comments or the STL header); empty or "none": untagged (Slicer then assumes LPS).
  * Throws std::runtime_error naming the file: an unsupported extension, an empty mesh, a failed write. */
void saveMesh (const std::string &path, const pcl::PolygonMesh &mesh, const std::string &space = "");

/** A .vtp (VTK XML poly data) of the mesh with one value per vertex as the point scalars named `name` (e.g. a
  * distance in mm), for 3D Slicer / ParaView; coordinates as in `mesh`. `space` as in saveMesh ("lps" / "ras", written
  * as the string field data "SPACE" that Slicer's model reader looks for). Atomic (writeAtomically). Throws
  * std::runtime_error naming the file: not one value per vertex, a failed write. */
void writeMeshWithScalars (const std::string &path, const pcl::PolygonMesh &mesh, const Eigen::VectorXd &values,
                           const std::string &name, const std::string &space = "");
} // namespace pcl_neural_sdf
