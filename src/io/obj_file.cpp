#include "io/obj_file.h"
#include "io/poly_data_file.h"
#include <pcl_neural_sdf/io/file_read.h>
#include "io/printable.h"

#include <vtkOBJReader.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace pcl_neural_sdf
{
namespace detail
{
void
checkObjFile (const std::string &path)
{
  regularFileSize (path);
  // VTK's OBJ reader (behind PCL's) crashes on a face whose texture or normal index has no vt / vn line, and on an
  // empty index ("f 1/ 2/ 3/"); PCL's and VTK's readers take "nan" and words as numbers or zeros. First the element
  // counts (and finite vertices), then every index of every face, line and point against them.
  std::ifstream f (path);
  std::string line;
  std::uint64_t lineno = 0;
  std::uint64_t total[3] = {0, 0, 0};  // v, vt, vn
  const auto kind = [] (const std::string &key) { return key == "v" ? 0 : key == "vt" ? 1 : key == "vn" ? 2 : -1; };
  while (std::getline (f, line))
  {
    ++lineno;
    std::istringstream ls (line);
    std::string key;
    ls >> key;
    const int k = kind (key);
    if (k < 0)
      continue;
    ++total[k];
    if (k != 0)
      continue;
    const std::string rest = line.substr (line.find ('v') + 1);
    const char *c = rest.c_str ();
    for (int d = 0; d < 3; ++d)
    {
      char *end = nullptr;
      const double x = std::strtod (c, &end);
      if (end == c || !std::isfinite (x))
        failReading (path, "line " + std::to_string (lineno) + ": vertex coordinate '" +
                        printableWord (c, rest.c_str () + rest.size ()) + "' is not a finite number");
      c = end;
    }
  }
  static const char *const names[3] = {"vertex", "texture coordinate", "normal"};
  static const char *const plural[3] = {"vertices", "texture coordinates", "normals"};
  f.clear ();
  f.seekg (0);
  lineno = 0;
  std::uint64_t seen[3] = {0, 0, 0};
  std::string face_form;  // the first face index's form: v, v/t, v//n or v/t/n
  while (std::getline (f, line))
  {
    ++lineno;
    std::istringstream ls (line);
    std::string key, word;
    ls >> key;
    const int k = kind (key);
    if (k >= 0)
      ++seen[k];
    if (key != "f" && key != "l" && key != "p")
      continue;
    const std::string where = "line " + std::to_string (lineno) + ": ";
    while (ls >> word)
    {
      if (key == "f")  // VTK's reader drops the faces of a file whose faces are written in different index forms
      {
        const std::size_t slashes = std::size_t (std::count (word.begin (), word.end (), '/'));
        const std::string form = slashes == 0 ? "v" : slashes == 1 ? "v/t" : word.find ("//") != std::string::npos ? "v//n" : "v/t/n";
        // (measured on VTK 9.1: 2 of 4 faces mixing v and v/t/n loaded, 3 of 4 mixing v/t/n, v//n and v/t)
        if (face_form.empty ())
          face_form = form;
        else if (form != face_form)
          failReading (path, where + "faces mix the index forms " + face_form + " and " + form +
                                 " (VTK's reader would drop some faces): write every face the same way");
      }
      // v, v/t, v//n or v/t/n: 1-based, negative counts back from the elements read so far.
      std::size_t start = 0;
      for (int part = 0; part < 3 && start <= word.size (); ++part)
      {
        const std::size_t slash = std::min (word.find ('/', start), word.size ());
        const std::string index = word.substr (start, slash - start);
        const bool last = slash == word.size ();
        start = slash + 1;
        if (index.empty () && part == 1 && !last)
          continue;  // "v//n"
        char *end = nullptr;
        const long long i = std::strtoll (index.c_str (), &end, 10);
        if (index.empty () || *end != '\0')
          failReading (path, where + "face index '" + printable (word) +
                          "' is not v, v/t, v//n or v/t/n");
        const long long resolved = i < 0 ? (long long) (seen[part]) + i + 1 : i;
        if (i == 0 || resolved < 1 || resolved > (long long) (total[part]))
          failReading (path, where + "face refers to " + names[part] + " " + std::to_string (i) + ", but there are " +
                          std::to_string (total[part]) + " " + plural[part]);
        if (last)
          break;
        if (part == 2)
          failReading (path, where + "face index '" + printable (word) +
                          "' has more than three parts");
      }
    }
  }
}

vtkSmartPointer<vtkPolyData>
readObjFile (const std::string &path)
{
  checkObjFile (path);
  return readWithVtk<vtkOBJReader> (path);
}
} // namespace detail
} // namespace pcl_neural_sdf
