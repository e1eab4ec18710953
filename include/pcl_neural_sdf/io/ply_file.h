// PLY files, read by our own strict reader: VTK 9.1's frees twice on a file without a final newline and overruns on
// lines over 4 KiB; PCL's builds width × height points from an obj_info line.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
/** What the mesh and cloud readers take from a PLY file: the vertex element's x, y, z (any numeric type, as float)
  * and the face element's vertex_indices (or vertex_index) lists. Other elements and properties are read and
  * skipped. */
struct PlyData
{
  std::vector<std::array<float, 3>> vertices;
  std::vector<std::vector<std::uint32_t>> faces;  ///< each at least 3 indices, every one below vertices.size ()
  /** The vertex element's nx, ny, nz, one per vertex, where it has all three; empty otherwise. */
  std::vector<std::array<float, 3>> normals;
};

/** Reads a PLY file: ASCII, binary little or big endian; a vertex element with x, y and z; an optional face element
  * with one list of vertex indices; any other elements, properties and list types. The header is checked line by line
  * (10 000 lines at most, one format line, no control bytes, every element with properties, every property with one
  * name) and every count against the bytes present before anything is reserved; ASCII data is one element per line
  * (the last one may lack its newline), every value a number; a face has 3 to 10⁶ indices, each an existing vertex.
  * Throws std::runtime_error "<path>: <problem>" (bytes of the file quoted printably). */
PlyData readPlyFile (const std::string &path);

/** readPlyFile, for a check only: the vertex count. */
std::uint64_t checkPlyFile (const std::string &path);
} // namespace pcl_neural_sdf
