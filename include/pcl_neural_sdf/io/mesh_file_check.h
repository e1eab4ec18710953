// Structure checks of mesh files before a third-party reader sees them (VTK 9.1's PLY reader frees twice on some
// malformed files; VTK's readers allocate whatever a header claims).
#pragma once

#include <cstdint>
#include <string>

namespace pcl_neural_sdf
{
/** PLY (ASCII or binary, either byte order): the header well formed with a vertex element holding x, y, z, the element counts it claims within the bytes
  * present, every face index within the vertex count, numbers where numbers belong. */
/** Returns the vertex count. ASCII data is checked a line per element, as the readers read it. */
std::uint64_t checkPlyFile (const std::string &path);
/** Binary STL: the triangle count of its header equal to what its size holds (ASCII STL passes). */
void checkStlFile (const std::string &path);
/** OBJ: every vertex three finite numbers, every face index (1-based, negative = relative) within the vertices. */
void checkObjFile (const std::string &path);
/** The check of `path`'s format by its extension (.ply, .stl, .obj; nothing for others: legacy .vtk is read by
  * readLegacyVtkMesh, which checks as it reads).
  * Each walks the file without allocating beyond its size and throws std::runtime_error "<path>: <problem>" (a
  * missing file or a directory included). */
void checkMeshFile (const std::string &path);
} // namespace pcl_neural_sdf
