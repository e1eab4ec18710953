// Structure checks of mesh files before a third-party reader sees them (VTK's readers allocate whatever a header
// claims). PLY files are read by our own reader (ply_file.h).
#pragma once

#include <pcl_neural_sdf/io/ply_file.h>

#include <cstdint>
#include <string>

namespace pcl_neural_sdf
{
/** Binary STL: the triangle count of its header equal to what its size holds (ASCII STL passes). */
void checkStlFile (const std::string &path);
/** OBJ: every vertex three finite numbers, every face index (1-based, negative = relative) within the vertices. */
void checkObjFile (const std::string &path);
/** The check of `path`'s format by its extension (.ply: readPlyFile; .stl, .obj; nothing for others: legacy .vtk is
  * read by readLegacyVtkMesh, which checks as it reads).
  * Each walks the file without allocating beyond its size and throws std::runtime_error "<path>: <problem>" (a
  * missing file or a directory included). */
void checkMeshFile (const std::string &path);
} // namespace pcl_neural_sdf
