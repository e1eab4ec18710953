// A folder of PNG masks with a CSV of poses: tracked sequences for users without PLUS.
#include <pcl_neural_sdf/io/png_sequence.h>
#include <pcl_neural_sdf/io/atomic_file.h>
#include <pcl_neural_sdf/io/file_read.h>

#include "io/sequence_format.h"

#include <vtkImageData.h>
#include <vtkPNGReader.h>
#include <vtkPNGWriter.h>
#include <vtkPointData.h>
#include <vtkSmartPointer.h>
#include <vtkUnsignedCharArray.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace pcl_neural_sdf
{
using namespace detail;

TrackedSequence
readPngFolder (const std::string &folder)
{
  const std::string csv = folder + "/poses.csv";
  regularFileSize (csv);
  std::ifstream f (csv);
  if (!f)
    fail (csv, "cannot open for reading");
  TrackedSequence seq;
  std::string line;
  std::getline (f, line);  // header
  std::size_t lineno = 1;
  while (std::getline (f, line))
  {
    ++lineno;
    if (trim (line).empty ())
      continue;
    std::replace (line.begin (), line.end (), ',', ' ');
    std::istringstream ls (line);
    std::string file;
    TrackedFrame fr;
    ls >> file >> fr.timestamp;
    std::string rest ((std::istreambuf_iterator<char> (ls)), std::istreambuf_iterator<char> ());
    fr.transforms["ProbeToTracker"] = parsePlusMatrix (rest, csv, "line " + std::to_string (lineno));
    const std::string png = folder + "/" + file;
    if (!std::ifstream (png))
      fail (png, "cannot open for reading (listed on line " + std::to_string (lineno) + " of poses.csv)");
    auto reader = vtkSmartPointer<vtkPNGReader>::New ();
    if (!reader->CanReadFile (png.c_str ()))
      fail (png, "not a PNG file");
    reader->SetFileName (png.c_str ());
    reader->Update ();
    vtkImageData *img = reader->GetOutput ();
    int dims[3];
    img->GetDimensions (dims);
    if (img->GetScalarType () != VTK_UNSIGNED_CHAR)
      fail (png, "only 8-bit PNG masks are supported");
    if (seq.frames.empty ())
    {
      seq.width = dims[0];
      seq.height = dims[1];
    }
    else if (dims[0] != seq.width || dims[1] != seq.height)
      fail (png, "mask size " + std::to_string (dims[0]) + "x" + std::to_string (dims[1]) + " differs from the first mask's");
    const int nc = img->GetNumberOfScalarComponents ();
    const auto *p = static_cast<const std::uint8_t *> (img->GetScalarPointer ());
    fr.pixels.resize (std::size_t (dims[0]) * dims[1]);
    // VTK's image origin is the bottom-left pixel; the mask's first row in memory is the top one.
    for (int y = 0; y < dims[1]; ++y)
      for (int x = 0; x < dims[0]; ++x)
        fr.pixels[std::size_t (y) * dims[0] + x] = p[(std::size_t (dims[1] - 1 - y) * dims[0] + x) * nc];
    seq.frames.push_back (std::move (fr));
  }
  if (seq.frames.empty ())
    fail (csv, "lists no frames");
  return finishSequence (std::move (seq), csv);
}

void
writePngFolder (const std::string &folder, const TrackedSequence &seq)
{
  seq.validate ();
  std::ostringstream csv;
  csv << "file,timestamp,m00,m01,m02,m03,m10,m11,m12,m13,m20,m21,m22,m23,m30,m31,m32,m33\n";
  for (std::size_t i = 0; i < seq.frames.size (); ++i)
  {
    const TrackedFrame &f = seq.frames[i];
    const Eigen::Matrix4d *m = f.validTransform ("ProbeToTracker");
    if (!m)
      continue;
    char name[32];
    std::snprintf (name, sizeof name, "frame_%04zu.png", i);
    auto img = vtkSmartPointer<vtkImageData>::New ();
    img->SetDimensions (seq.width, seq.height, 1);
    img->AllocateScalars (VTK_UNSIGNED_CHAR, 1);
    auto *p = static_cast<std::uint8_t *> (img->GetScalarPointer ());
    for (int y = 0; y < seq.height; ++y)
      for (int x = 0; x < seq.width; ++x)
        p[std::size_t (seq.height - 1 - y) * seq.width + x] = f.pixels[std::size_t (y) * seq.width + x];
    writeAtomically (folder + "/" + name, [&] (const std::string &tmp) {
      auto w = vtkSmartPointer<vtkPNGWriter>::New ();
      w->SetFileName (tmp.c_str ());
      w->SetInputData (img);
      w->Write ();
      return w->GetErrorCode () == 0;
    });
    csv << name << "," << std::setprecision (12) << f.timestamp;
    for (int k = 0; k < 16; ++k)
      csv << "," << (*m) (k / 4, k % 4);
    csv << "\n";
  }
  writeFileAtomically (folder + "/poses.csv", csv.str ());
}
} // namespace pcl_neural_sdf
