// The io layer called directly: mesh and cloud readers refuse malformed files with one message naming the file, and
// writers never leave a partial file or destroy an existing one. (The tools' command-line contract for the same cases
// is in test_tools.cpp, Reliability.*.)
#include <pcl_neural_sdf/io/tracked_sequence.h>
#include <pcl_neural_sdf/io/plus_config.h>
#include <pcl_neural_sdf/io/atomic_file.h>
#include <pcl_neural_sdf/io/cloud_io.h>
#include <pcl_neural_sdf/io/file_read.h>
#include <pcl_neural_sdf/io/json_writer.h>
#include <pcl_neural_sdf/io/mesh_io.h>
#include <pcl_neural_sdf/io/ply_file.h>
#include <pcl_neural_sdf/io/volume_io.h>

#include "io/obj_file.h"

#include <pcl/io/vtk_lib_io.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <csignal>
#include <dirent.h>
#include <memory>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

using namespace pcl_neural_sdf;

namespace
{
std::string
scratch (const std::string &name)
{
  return ::testing::TempDir () + "pns_io_" + std::to_string (::getpid ()) + "_" + name;
}

std::string
write (const std::string &name, const std::string &text)
{
  const std::string path = scratch (name);
  std::ofstream (path, std::ios::binary) << text;
  return path;
}

std::string
slurp (const std::string &path)
{
  std::ifstream f (path, std::ios::binary);
  return std::string ((std::istreambuf_iterator<char> (f)), std::istreambuf_iterator<char> ());
}

/** The message of what `f` throws (empty when it does not throw). */
template <typename F>
std::string
errorOf (F &&f)
{
  try
  {
    f ();
  }
  catch (const std::exception &e)
  {
    return e.what ();
  }
  return "";
}

const std::string kTetra = "v 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 0 10\n";
} // namespace

TEST (MeshIo, ObjFaceIndicesOfEveryKindAreCheckedAgainstTheirElements)
{
  // VTK 9.1's OBJ reader segfaults on a texture or normal index without vt / vn lines, and on an empty index.
  struct Case
  {
    std::string body, message;
  };
  const Case bad[] = {
      {"f 1/1 2/1 3/1\n", "texture coordinate 1, but there are 0 texture coordinates"},
      {"f 1//1 2//1 3//1\n", "normal 1, but there are 0 normals"},
      {"f 1/ 2/ 3/\n", "is not v, v/t, v//n or v/t/n"},
      {"f 1//-1 2 3\nvn 0 0 1\n", "normal -1, but there are 1 normals"},  // relative: none read yet
      {"f 1/1/1/1 2 3\nvt 0 0\nvn 0 0 1\n", "more than three parts"},
      {"f 1 2 9\n", "vertex 9, but there are 4 vertices"},
      {"f -5 1 2\n", "vertex -5"},
      {"l 1 7\n", "vertex 7"},
  };
  for (const auto &c : bad)
  {
    const std::string path = write ("bad.obj", kTetra + c.body);
    const std::string e = errorOf ([&] { loadMesh (path); });
    EXPECT_NE (e.find (path + ": line 5: "), std::string::npos) << c.body << " → " << e;
    EXPECT_NE (e.find (c.message), std::string::npos) << c.body << " → " << e;
  }
  // Texture coordinates and normals used correctly, relative indices, a tab after the keyword.
  // Relative and absolute indices, a tab; one index form for every face (VTK drops faces of files that mix them).
  const std::string good = write ("good.obj", kTetra + "vt 0 0\nvn 0 0 1\nf 1/1/1 3/1/1 2/-1/-1\nf 1/1/1 2/1/1 4/1/1\n"
                                              "f 2/1/1 3/1/1 4/1/1\nf\t-4/1/1 -1/1/1 -2/1/1\n");
  EXPECT_EQ (errorOf ([&] { pcl_neural_sdf::detail::checkObjFile (good); }), "");
  EXPECT_EQ (errorOf ([&] { loadMesh (good); }), "");
  EXPECT_EQ (loadMesh (good).polygons.size (), 4u);
  for (const std::string &mixed : {std::string ("f 1//1 2//1 4//1\nf 2/1 3/1 4/1\n"), std::string ("f 1 2 3\nf 1/1/1 2/1/1 4/1/1\n")})
    EXPECT_NE (errorOf ([&] { pcl_neural_sdf::detail::checkObjFile (write ("mixed2.obj", kTetra + "vt 0 0\nvn 0 0 1\n" + mixed)); }).find ("faces mix"),
               std::string::npos);
}

TEST (MeshIo, MissingUnsupportedAndEmptyMeshesNameTheFile)
{
  EXPECT_NE (errorOf ([] { loadMesh (scratch ("missing.ply")); }).find ("cannot open"), std::string::npos);
  const std::string txt = write ("mesh.txt", "x");
  EXPECT_NE (errorOf ([&] { loadMesh (txt); }).find ("unsupported mesh format '.txt'"), std::string::npos);
  const std::string empty = write ("empty.obj", "# nothing\n");
  EXPECT_NE (errorOf ([&] { loadMesh (empty); }).find (empty + ": "), std::string::npos);
  pcl::PolygonMesh none;
  const std::string out = scratch ("none.ply");
  EXPECT_NE (errorOf ([&] { saveMesh (out, none); }).find ("the mesh is empty"), std::string::npos);
  struct stat st;
  EXPECT_NE (::stat (out.c_str (), &st), 0) << "an empty mesh was written";
}

TEST (MeshIo, WhatIsWrittenReadsBackTagged)
{
  const std::string obj = write ("tetra.obj", kTetra + "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
  const pcl::PolygonMesh mesh = loadMesh (obj);
  for (const std::string ext : {".ply", ".stl", ".obj", ".vtk"})
  {
    const std::string out = scratch ("back" + ext);
    saveMesh (out, mesh, "ras");
    EXPECT_NE (slurp (out).find ("SPACE=RAS"), std::string::npos) << ext;
    const pcl::PolygonMesh back = loadMesh (out);
    EXPECT_EQ (back.polygons.size (), 4u) << ext;
  }
}

TEST (MeshIo, PerVertexValuesAreWrittenAsVtpOrRefused)
{
  const pcl::PolygonMesh mesh = loadMesh (write ("tetra_v.obj", kTetra + "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"));
  const std::string vtp = scratch ("values.vtp");
  writeMeshWithScalars (vtp, mesh, Eigen::Vector4d (0.5, 1, 2, 4), "distance", "lps");
  const std::string text = slurp (vtp);
  EXPECT_NE (text.find ("Name=\"distance\""), std::string::npos);
  EXPECT_NE (text.find ("NumberOfPoints=\"4\""), std::string::npos);
  EXPECT_NE (text.find ("Name=\"SPACE\""), std::string::npos);
  EXPECT_NE (errorOf ([&] { writeMeshWithScalars (vtp, mesh, Eigen::Vector3d (1, 2, 3), "distance"); })
                 .find ("one value per vertex"), std::string::npos);
  EXPECT_EQ (slurp (vtp), text);  // the refused write left the file as it was
  EXPECT_NE (errorOf ([&] { writeMeshWithScalars (scratch ("values.ply"), mesh, Eigen::Vector4d::Zero (), "d"); })
                 .find ("values.ply"), std::string::npos);
}

TEST (VolumeIo, CountsAreWrittenAsMetaImageOrVtiOrRefused)
{
  const std::vector<std::uint32_t> counts{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11};
  const CountVolumeView v{Eigen::Vector3i (3, 2, 2), 0.5, Eigen::Vector3d (1, 2, 3), counts};
  const std::string mha = scratch ("counts.mha"), vti = scratch ("counts.vti");
  writeCountVolume (mha, v, "occupancy");
  writeCountVolume (vti, v, "occupancy");
  const std::string m = slurp (mha);
  EXPECT_NE (m.find ("DimSize = 3 2 2\n"), std::string::npos);
  EXPECT_NE (m.find ("Offset = 1 2 3\n"), std::string::npos);
  EXPECT_NE (m.find ("ElementSpacing = 0.5 0.5 0.5\n"), std::string::npos);
  ASSERT_GE (m.size (), counts.size () * 4);
  EXPECT_EQ (m.substr (m.size () - counts.size () * 4),
             std::string (reinterpret_cast<const char *> (counts.data ()), counts.size () * 4));  // raw, little endian
  EXPECT_NE (slurp (vti).find ("Name=\"occupancy\""), std::string::npos);
  const std::vector<std::uint32_t> short_counts (5, 1);
  EXPECT_NE (errorOf ([&] { writeCountVolume (mha, {v.dims, 0.5, v.origin, short_counts}, "occupancy"); })
                 .find ("do not fill the 3x2x2 grid"), std::string::npos);
  EXPECT_EQ (slurp (mha), m);
  EXPECT_NE (errorOf ([&] { writeCountVolume (scratch ("counts.nii"), v, "occupancy"); }).find ("counts.nii"),
             std::string::npos);
}

TEST (MeshIo, LegacyVtkIsReadAsVtkWritesIt)
{
  const pcl::PolygonMesh mesh = loadMesh (write ("t.obj", kTetra + "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"));
  // VTK's own writer (binary legacy, via PCL) and PCL's ASCII writer.
  const std::string vtk_binary = scratch ("vtk_writer.vtk"), pcl_ascii = scratch ("pcl_writer.vtk");
  ASSERT_TRUE (pcl::io::savePolygonFileVTK (vtk_binary, mesh, true));
  saveMesh (pcl_ascii, mesh);
  for (const auto &path : {vtk_binary, pcl_ascii})
  {
    const pcl::PolygonMesh back = readLegacyVtkMesh (path);
    ASSERT_EQ (back.polygons.size (), 4u) << path;
    EXPECT_EQ (back.polygons[3].vertices, mesh.polygons[3].vertices) << path;
    EXPECT_EQ (back.cloud.width, 4u) << path;
  }
  // A hand-made 5.1 file with OFFSETS / CONNECTIVITY, point data after the polygons.
  const std::string v51 = write ("v51.vtk", "# vtk DataFile Version 5.1\ntitle\nASCII\nDATASET POLYDATA\nPOINTS 4 float\n"
                                            "0 0 0 10 0 0 0 10 0 0 0 10\nMETADATA\nINFORMATION 0\n\nPOLYGONS 3 6\n"
                                            "OFFSETS vtktypeint64\n0 3 6\nCONNECTIVITY vtktypeint64\n0 2 1 0 1 3\n"
                                            "POINT_DATA 4\nSCALARS s float\nLOOKUP_TABLE default\n1 2 3 4\n");
  EXPECT_EQ (readLegacyVtkMesh (v51).polygons.size (), 2u);
  // Short sections, words for numbers, indices beyond the points: one message each (VTK's reader crashed).
  const std::string head = "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\n";
  const std::pair<std::string, std::string> bad[] = {
      {"POINTS 4 float\n0 0 0\n1 0 0\nPOLYGONS 1 4\n3 0 1 2\n", "'POLYGONS' is not a number"},
      {"POINTS 3 float\n0 0 0 1 0 0 0 1 0\nPOLYGONS 1 4\n3 0 1 7\n", "refers to point 7"},
      {"POINTS 3 float\n0 0 0 1 0 0 0 1 0\nPOLYGONS 2 4\n3 0 1 2\n", "does not fit"},
      {"POINTS 3 float\n0 0 0 1 0 0 0 1 nan\nPOLYGONS 1 4\n3 0 1 2\n", "point 2 is not finite"},
      {"POINTS 3 float\n0 0 0 1 0 0 0 1 0\nPOLYGONS 1000000000 4000000000\n3 0 1 2\n", "truncated"},
      {"POINTS 3 quaternion\n0 0 0 1 0 0 0 1 0\n", "data type 'quaternion'"},
  };
  for (const auto &c : bad)
  {
    const std::string path = write ("bad.vtk", head + c.first);
    const std::string e = errorOf ([&] { loadMesh (path); });
    EXPECT_NE (e.find (path + ": "), std::string::npos) << e;
    EXPECT_NE (e.find (c.second), std::string::npos) << c.first << " → " << e;
  }
  EXPECT_NE (errorOf ([&] { loadMesh (write ("grid.vtk", "# vtk DataFile Version 3.0\nt\nASCII\nDATASET STRUCTURED_POINTS\n")); })
                 .find ("not a VTK POLYDATA file"),
             std::string::npos);
}

TEST (MeshIo, PlyFacesWithoutAVertexIndexListAreRefused)
{
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                           "element face 1\n";
  const std::string pts = "end_header\n0 0 0\n1 0 0\n0 1 0\n";
  EXPECT_NE (errorOf ([&] { loadMesh (write ("a.ply", head + "property int vertex_indices\n" + pts + "3\n")); }).find ("not a list"),
             std::string::npos);
  EXPECT_NE (errorOf ([&] { loadMesh (write ("b.ply", head + "property list uchar int vertexOindices\n" + pts + "3 0 1 2\n")); })
                 .find ("needs one vertex_indices list"),
             std::string::npos);
  EXPECT_NE (errorOf ([&] { loadMesh (write ("c.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n")); })
                 .find ("no PLY 'vertex' element with x, y and z"),
             std::string::npos);
  EXPECT_EQ (loadMesh (write ("d.ply", head + "property list uchar int vertex_index\n" + pts + "3 0 1 2\n")).polygons.size (), 1u);
  // A word ends at a blank, as VTK splits it: "10+0" is one word, not 10 and +0 (VTK then parsed a missing word).
  const std::string glued = head + "property list uchar int vertex_indices\nend_header\n0 0 0\n0 10+0\n0 1 0\n3 0 1 2\n";
  EXPECT_NE (errorOf ([&] { loadMesh (write ("e.ply", glued)); }).find ("vertex 1 y: '10+0' is not a number"), std::string::npos);
  // One element per line: a blank line in the body is an element of no words to VTK (it parsed missing words).
  const std::string gap = head + "property list uchar int vertex_indices\nend_header\n0 0 0\n\n1 0 0\n0 1 0\n3 0 1 2\n";
  EXPECT_NE (errorOf ([&] { loadMesh (write ("f.ply", gap)); }).find ("the line of vertex 1 is empty"), std::string::npos);
  const std::string crlf = head + "property list uchar int vertex_indices\r\nend_header\r\n0 0 0\r\n1 0 0\r\n0 1 0\r\n3 0 1 2\r\n";
  EXPECT_EQ (loadMesh (write ("g.ply", crlf)).polygons.size (), 1u) << "CR LF line ends are fine";
  const std::string blank_header = "ply\nformat ascii 1.0\nelement vertex 3\n\nproperty float x\nproperty float y\nproperty float z\n"
                                   "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  EXPECT_NE (errorOf ([&] { loadMesh (write ("h.ply", blank_header)); }).find ("PLY header line 4 is empty"), std::string::npos);
  const std::string unnamed = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                              "element face 1\nproperty list uchar int \nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  EXPECT_NE (errorOf ([&] { loadMesh (write ("i.ply", unnamed)); }).find ("needs exactly one name"), std::string::npos);
}

TEST (JsonWriter, KeysInOrderEscapedStringsNullForNonFiniteAndNesting)
{
  Json inner;
  inner.set ("n", 3).set ("ok", true);
  Json j;
  j.set ("text", "a \"quoted\" \\ path\nline\x01").set ("nan", std::nan ("")).set ("x", 0.125).set ("inner", inner);
  EXPECT_EQ (j.str (), "{\n  \"text\": \"a \\\"quoted\\\" \\\\ path\\nline\\u0001\",\n  \"nan\": null,\n  \"x\": 0.125,\n"
                       "  \"inner\": {\n    \"n\": 3,\n    \"ok\": true\n  }\n}");
}

TEST (FileRead, DirectoriesAndMissingFilesAreNamedAsSuch)
{
  EXPECT_NE (errorOf ([] { regularFileSize (scratch ("nothing_here")); }).find ("cannot open for reading"), std::string::npos);
  // Directories named like the files each reader takes.
  for (const char *name_c : {"folder.pcd", "folder.mha", "folder.nrrd", "folder.ply", "folder.vtk", "folder.xml"})
  {
    const std::string name = name_c;
    const std::string dir = scratch (name);
    ::mkdir (dir.c_str (), 0755);
    const std::string e = errorOf ([&] {
      const std::string ext = name.substr (name.find ('.') + 1);
      if (ext == "pcd")
        loadPointCloud (dir);
      else if (ext == "mha" || ext == "nrrd")
        readTrackedSequence (dir);
      else if (ext == "xml")
        readConfigTransform (dir, "Image", "Probe");
      else
        loadMesh (dir);
    });
    EXPECT_NE (e.find (dir + ": not a regular file"), std::string::npos) << e;
    ::rmdir (dir.c_str ());
  }
  const std::string f = write ("five.txt", "12345");
  EXPECT_EQ (regularFileSize (f), 5u);
  EXPECT_EQ (readWholeFile (f), "12345");
  EXPECT_NE (errorOf ([&] { readWholeFile (f, 4); }).find ("larger than 4 bytes"), std::string::npos);
}

TEST (AtomicFile, AFailedWriteLeavesTheOldFileAndNoPartialFile)
{
  const std::string path = scratch ("keep.txt");
  writeFileAtomically (path, "old");
  EXPECT_THROW (writeAtomically (path, [] (const std::string &tmp) {
                  std::ofstream (tmp) << "half";
                  return false;
                }),
                std::runtime_error);
  EXPECT_THROW (writeAtomically (path, [] (const std::string &tmp) -> bool {
                  std::ofstream (tmp) << "half";
                  throw std::runtime_error ("interrupted");
                }),
                std::runtime_error);
  EXPECT_EQ (slurp (path), "old");
  struct stat st;
  EXPECT_NE (::stat (temporaryName (path).c_str (), &st), 0) << "a partial file was left";
  // Output paths are checked before any work: extension, directory, folder.
  EXPECT_NE (errorOf ([] { checkWritable (::testing::TempDir (), {}); }).find ("is a directory"), std::string::npos);
  EXPECT_NE (errorOf ([] { checkWritable ("/nonexistent_folder/x.ply", {".ply"}); }).find ("cannot write in folder"),
            std::string::npos);
  EXPECT_NE (errorOf ([&] { checkWritable (path, {".ply", ".stl"}); }).find ("use .ply, .stl"), std::string::npos);
  EXPECT_EQ (lowerExtension ("/a.b/c.PLY"), ".ply");
  EXPECT_EQ (lowerExtension ("/a.b/c"), "");
}

TEST (CloudIo, XyzAndPcdAreReadOrRefusedWithTheLine)
{
  const std::string xyz = write ("p.xyz", "# comment\n1 2 3\n4,5,6\n\n7\t8\t9\n");
  EXPECT_EQ (loadPointCloud (xyz)->size (), 3u);
  const std::string bad = write ("bad.xyz", "1 2 3\n4 five 6\n");
  EXPECT_NE (errorOf ([&] { loadPointCloud (bad); }).find (bad + ": line 2 is not 'x y z'"), std::string::npos);
  const std::string pcd = write ("noxyz.pcd", "VERSION .7\nFIELDS a b\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 1\nHEIGHT 1\n"
                                              "POINTS 1\nDATA ascii\n1 2\n");
  EXPECT_NE (errorOf ([&] { loadPointCloud (pcd); }).find ("no x y z fields"), std::string::npos);
  pcl::PointCloud<pcl::PointXYZ> cloud;
  cloud.push_back ({1, 2, 3});
  const std::string out = scratch ("out.pcd");
  savePointCloud (out, cloud);
  EXPECT_EQ (loadPointCloud (out)->size (), 1u);
}

TEST (CloudIo, NormalsAreReadWhereTheFileHasThem)
{
  bool has = true;
  // x y z only: no normals, zeros.
  auto c = loadPointCloudWithNormals (write ("n3.xyz", "1 2 3\n4 5 6\n"), has);
  EXPECT_FALSE (has);
  ASSERT_EQ (c->size (), 2u);
  EXPECT_EQ ((*c)[1].normal_z, 0.f);
  // Six numbers on the first point's line: normals, and every line must have them.
  c = loadPointCloudWithNormals (write ("n6.xyz", "# x y z nx ny nz\n1 2 3 0 0 1\n4,5,6,1,0,0\n"), has);
  EXPECT_TRUE (has);
  ASSERT_EQ (c->size (), 2u);
  EXPECT_EQ ((*c)[0].normal_z, 1.f);
  EXPECT_EQ ((*c)[1].normal_x, 1.f);
  EXPECT_EQ ((*c)[1].x, 4.f);
  const std::string short_line = write ("n6bad.xyz", "1 2 3 0 0 1\n4 5 6\n");
  EXPECT_NE (errorOf ([&] { loadPointCloudWithNormals (short_line, has); }).find (short_line + ": line 2 is not 'x y z nx ny nz'"),
             std::string::npos);
  EXPECT_EQ (loadPointCloud (short_line)->size (), 2u);  // x y z alone reads what it needs of each line
  // PLY vertex nx ny nz.
  c = loadPointCloudWithNormals (write ("n.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                                                 "property float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
                                                 "end_header\n0 0 0 0 1 0\n1 1 1 0 0 -1\n"), has);
  EXPECT_TRUE (has);
  ASSERT_EQ (c->size (), 2u);
  EXPECT_EQ ((*c)[0].normal_y, 1.f);
  EXPECT_EQ ((*c)[1].normal_z, -1.f);
  c = loadPointCloudWithNormals (write ("p.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                                                 "property float z\nend_header\n0 0 0\n"), has);
  EXPECT_FALSE (has);
  // PCD normal_x normal_y normal_z.
  c = loadPointCloudWithNormals (write ("n.pcd", "VERSION .7\nFIELDS x y z normal_x normal_y normal_z\nSIZE 4 4 4 4 4 4\n"
                                                 "TYPE F F F F F F\nCOUNT 1 1 1 1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\n"
                                                 "DATA ascii\n1 2 3 0 0 1\n"), has);
  EXPECT_TRUE (has);
  ASSERT_EQ (c->size (), 1u);
  EXPECT_EQ ((*c)[0].normal_z, 1.f);
  EXPECT_EQ ((*c)[0].y, 2.f);
  c = loadPointCloudWithNormals (write ("p.pcd", "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\n"
                                                 "HEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n"), has);
  EXPECT_FALSE (has);
}

TEST (PlusXml, NestingHiddenInAttributeValuesIsStillCounted)
{
  // A value holding "/>" made the old depth scan see a self-closing tag while the parser opened an element.
  std::string deep = "<PlusConfiguration>";
  for (int i = 0; i < 20000; ++i)
    deep += "<a b=\"/>\">";
  const std::string path = write ("deep_attr.xml", deep);
  EXPECT_NE (errorOf ([&] { readConfigTransform (path, "Image", "Probe"); }).find ("nested deeper than 256"),
            std::string::npos);
  // Comments, CDATA and processing instructions holding tags do not count; a shallow file reads.
  const std::string ok = write ("ok.xml", "<?xml version=\"1.0\"?><!-- <a><a><a> --><PlusConfiguration><![CDATA[<x><x>]]>"
                                          "<CoordinateDefinitions><Transform From=\"Image\" To=\"Probe\" Matrix=\"1 0 0 0 "
                                          "0 1 0 0 0 0 1 0 0 0 0 1\"/></CoordinateDefinitions></PlusConfiguration>");
  EXPECT_EQ (errorOf ([&] { readConfigTransform (ok, "Image", "Probe"); }), "");
}

namespace
{
/** `v` as `n` bytes in the byte order asked for. */
template <typename T>
std::string
bytesOf (T v, bool big_endian)
{
  std::string b (sizeof (T), '\0');
  std::memcpy (&b[0], &v, sizeof (T));
  if (big_endian)
    std::reverse (b.begin (), b.end ());
  return b;
}

const float kTetraVertices[4][3] = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0, 0, 10}};
const int kTetraFaces[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};

/** A tetrahedron as PLY in `format`, with properties the reader must skip: a double x, a normal, a colour, a list of
  * texture coordinates on the faces, face indices as uint16 in a uint8-counted list, and an extra element. */
std::string
tetraPly (const std::string &format)
{
  const bool ascii = format == "ascii", big = format == "binary_big_endian";
  std::string h = "ply\nformat " + format + " 1.0\ncomment made by a test\nelement vertex 4\nproperty double x\n"
                  "property float nx\nproperty float y\nproperty float z\nproperty uchar red\nelement face 4\n"
                  "property list uchar ushort vertex_indices\nproperty list int float texcoord\nelement edge 1\n"
                  "property int vertex1\nproperty int vertex2\nend_header\n";
  std::string body;
  for (const auto &v : kTetraVertices)
    body += ascii ? std::to_string (double (v[0])) + " 0.5 " + std::to_string (v[1]) + " " + std::to_string (v[2]) + " 200\n"
                  : bytesOf (double (v[0]), big) + bytesOf (0.5f, big) + bytesOf (v[1], big) + bytesOf (v[2], big) +
                        bytesOf (std::uint8_t (200), big);
  for (const auto &f : kTetraFaces)
  {
    if (ascii)
      body += "3 " + std::to_string (f[0]) + " " + std::to_string (f[1]) + " " + std::to_string (f[2]) + " 2 0.25 0.75\n";
    else
    {
      body += bytesOf (std::uint8_t (3), big);
      for (int k = 0; k < 3; ++k)
        body += bytesOf (std::uint16_t (f[k]), big);
      body += bytesOf (std::int32_t (2), big) + bytesOf (0.25f, big) + bytesOf (0.75f, big);
    }
  }
  body += ascii ? "0 1\n" : bytesOf (std::int32_t (0), big) + bytesOf (std::int32_t (1), big);
  return h + body;
}

void
expectTetra (const PlyData &d, const std::string &what)
{
  ASSERT_EQ (d.vertices.size (), 4u) << what;
  ASSERT_EQ (d.faces.size (), 4u) << what;
  for (int i = 0; i < 4; ++i)
    for (int a = 0; a < 3; ++a)
    {
      EXPECT_EQ (d.vertices[std::size_t (i)][std::size_t (a)], kTetraVertices[i][a]) << what;
      EXPECT_EQ (d.faces[std::size_t (i)][std::size_t (a)], std::uint32_t (kTetraFaces[i][a])) << what;
    }
}
} // namespace

TEST (PlyReader, AsciiAndBothBinaryByteOrdersWithExtraPropertiesListTypesAndElements)
{
  for (const std::string format : {"ascii", "binary_little_endian", "binary_big_endian"})
  {
    const std::string path = write ("tetra_" + format + ".ply", tetraPly (format));
    expectTetra (readPlyFile (path), format);
    EXPECT_EQ (loadMesh (path).polygons.size (), 4u) << format;
    EXPECT_EQ (loadPointCloud (path)->size (), 4u) << format;
  }
}

TEST (PlyReader, FilesVtksReaderCrashedOnReadAsTheyAre)
{
  const std::string good = tetraPly ("ascii");
  // No newline after the last line (VTK 9.1: double free).
  expectTetra (readPlyFile (write ("no_final_newline.ply", good.substr (0, good.size () - 1))), "no final newline");
  // A header line over 4 KiB (VTK: segmentation fault), a 5000-character comment (VTK: refused as corrupt), a body
  // line over 4 KiB (VTK: invalid free).
  std::string wide_header = good;
  wide_header.replace (wide_header.find ("property float y"), 16, "property float" + std::string (5000, ' ') + "y");
  expectTetra (readPlyFile (write ("wide_header.ply", wide_header)), "a 5000-blank header line");
  std::string comment = good;
  comment.replace (comment.find ("made by a test"), 14, std::string (5000, 'c'));
  expectTetra (readPlyFile (write ("long_comment.ply", comment)), "a 5000-character comment");
  std::string wide_body = good;
  wide_body.insert (wide_body.find ("\n", wide_body.find ("end_header\n") + 11), std::string (5000, ' '));
  expectTetra (readPlyFile (write ("wide_body.ply", wide_body)), "a 5000-blank body line");
}

TEST (PlyReader, ObjInfoDoesNotSizeACloudAndLiesAreErrorsBeforeAllocating)
{
  // PCL's reader built num_cols × num_rows = 144 M points from these two lines (9 GB).
  const std::string grid = "ply\nformat ascii 1.0\nobj_info num_cols 12000\nobj_info num_rows 12000\nelement vertex 3\n"
                           "property float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
  EXPECT_EQ (loadPointCloud (write ("obj_info.ply", grid))->size (), 3u);
  // A vertex count the file cannot hold, a face list of 2^31 entries, an index past the vertices.
  const std::string head = "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
                           "property float y\nproperty float z\nend_header\n";
  EXPECT_NE (errorOf ([&] { readPlyFile (write ("huge.ply", head + std::string (24, '\0'))); }).find ("truncated"), std::string::npos);
  std::string long_list = tetraPly ("binary_little_endian");
  long_list.replace (long_list.find ("list uchar ushort"), 17, "list int ushort  ");
  EXPECT_NE (errorOf ([&] { readPlyFile (write ("long_list.ply", long_list)); }), "");
  std::string past = tetraPly ("ascii");
  past.replace (past.find ("3 1 2 3 "), 8, "3 1 2 9 ");
  EXPECT_NE (errorOf ([&] { readPlyFile (write ("past.ply", past)); }).find ("refers to vertex 9"), std::string::npos);
}

TEST (PlusXml, AMatrixOf17NumbersOrTwoTransformsBetweenTheFramesAreErrors)
{
  const std::string m = "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1";
  auto config = [] (const std::string &transforms) {
    return "<PlusConfiguration><CoordinateDefinitions>" + transforms + "</CoordinateDefinitions></PlusConfiguration>";
  };
  EXPECT_NE (errorOf ([&] { readConfigTransform (write ("c17.xml", config ("<Transform From=\"Image\" To=\"Probe\" Matrix=\"" + m + " 1\"/>")), "Image", "Probe"); })
                 .find ("more than 16 numbers"),
             std::string::npos);
  const std::string one = "<Transform From=\"Image\" To=\"Probe\" Matrix=\"" + m + "\"/>",
                    back = "<Transform From=\"Probe\" To=\"Image\" Matrix=\"" + m + "\"/>";
  EXPECT_NE (errorOf ([&] { readConfigTransform (write ("c2.xml", config (one + back)), "Image", "Probe"); }).find ("2 transforms between Image and Probe"),
             std::string::npos);
  EXPECT_TRUE (readConfigTransform (write ("c1.xml", config (back)), "Image", "Probe").isIdentity ());
  // The file's bytes are never echoed raw: an escape sequence in a matrix is quoted printably.
  const std::string esc = errorOf ([&] {
    readConfigTransform (write ("esc.xml", config ("<Transform From=\"Image\" To=\"Probe\" Matrix=\"1 \x1b[2J 0\"/>")), "Image", "Probe");
  });
  EXPECT_NE (esc, "");
  EXPECT_EQ (esc.find ('\x1b'), std::string::npos) << esc;
}

TEST (AtomicFile, ALongValidNameIsWrittenItsTemporaryWithinNameMax)
{
  // A 244-character name is valid; its hidden temporary used to exceed NAME_MAX and the write was refused.
  const std::string dir = ::testing::TempDir ();
  const std::string name = std::string (240, 'n') + ".ply";
  const std::string path = dir + name;
  EXPECT_LE (temporaryName (path).size () - dir.size (), 255u);
  writeFileAtomically (path, "mesh");
  EXPECT_EQ (slurp (path), "mesh");
  std::remove (path.c_str ());
}

TEST (AtomicFile, AFileThisRunReadIsNotOverwrittenUnderAnyName)
{
  const std::string path = write ("input.txt", "input");
  readWholeFile (path);
  const std::string other = ::testing::TempDir () + "./" + path.substr (::testing::TempDir ().size ());
  EXPECT_TRUE (isInputOfThisRun (other));
  EXPECT_NE (errorOf ([&] { writeFileAtomically (other, "output"); }).find ("one of this run's inputs"), std::string::npos);
  EXPECT_EQ (slurp (path), "input");
  EXPECT_FALSE (isInputOfThisRun (scratch ("never_read.txt")));
}

TEST (MeshIo, ObjFacesMixingIndexFormsAreRefused)
{
  // VTK's reader loaded 4 of these 8 faces: the "f a b c" ones or the "f a/t/n" ones, not both.
  std::string obj = kTetra + "vt 0 0\nvn 0 0 1\n";
  for (int i = 0; i < 4; ++i)
    obj += "f 1 2 3\nf 1/1/1 2/1/1 4/1/1\n";
  EXPECT_NE (errorOf ([&] { loadMesh (write ("mixed.obj", obj)); }).find ("faces mix the index forms v and v/t/n"),
             std::string::npos);
  EXPECT_EQ (loadMesh (write ("one_form.obj", kTetra + "vt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1\nf 1/1/1 2/1/1 4/1/1\n")).polygons.size (), 2u);
}

TEST (AtomicFile, AnOutputSetMovesItsFilesTogetherOrNotAtAll)
{
  const std::string a = scratch ("set_a.txt"), b = scratch ("set_b.txt");
  writeFileAtomically (a, "old a");
  writeFileAtomically (b, "old b");
  struct stat st;
  {
    OutputSet set;
    writeFileAtomically (a, "new a");
    EXPECT_EQ (slurp (a), "old a") << "moved into place before the set was committed";
    EXPECT_NE (errorOf ([&] { writeFileAtomically (a, "again"); }).find ("named twice as an output"), std::string::npos);
    writeFileAtomically (b, "new b");
    // Not committed (the run failed after writing both): both keep their old contents, no temporary is left.
  }
  EXPECT_EQ (slurp (a), "old a");
  EXPECT_EQ (slurp (b), "old b");
  EXPECT_NE (::stat (temporaryName (a).c_str (), &st), 0);
  EXPECT_NE (::stat (temporaryName (b).c_str (), &st), 0);
  {
    OutputSet set;
    writeFileAtomically (a, "new a");
    writeFileAtomically (b, "new b");
    set.commit ();
  }
  EXPECT_EQ (slurp (a), "new a");
  EXPECT_EQ (slurp (b), "new b");
}

TEST (AtomicFile, ATerminatedRunLeavesNoTemporaryAndEveryOldOutput)
{
  const std::string a = scratch ("term_a.txt"), b = scratch ("term_b.txt");
  writeFileAtomically (a, "old a");
  writeFileAtomically (b, "old b");
  const pid_t child = ::fork ();
  ASSERT_GE (child, 0);
  if (child == 0)
  {
    removeTemporariesOnSignals ();
    OutputSet set;
    writeFileAtomically (a, "new a");  // finished, waiting for the set
    writeAtomically (b, [] (const std::string &tmp) -> bool {  // half-written when the signal comes
      std::ofstream (tmp) << "half";
      ::raise (SIGTERM);
      return true;
    });
    ::_exit (0);
  }
  int status = 0;
  ASSERT_EQ (::waitpid (child, &status, 0), child);
  EXPECT_TRUE (WIFSIGNALED (status) && WTERMSIG (status) == SIGTERM);
  EXPECT_EQ (slurp (a), "old a");
  EXPECT_EQ (slurp (b), "old b");
  // The child's temporaries carry its pid: none of them is left in the folder.
  const std::string folder = ::testing::TempDir ();
  const std::string mark = ".partial." + std::to_string (child);
  std::unique_ptr<DIR, int (*) (DIR *)> dir (::opendir (folder.c_str ()), ::closedir);
  ASSERT_TRUE (dir);
  for (dirent *e = ::readdir (dir.get ()); e; e = ::readdir (dir.get ()))
    EXPECT_EQ (std::string (e->d_name).find (mark), std::string::npos) << e->d_name << " was left behind";
}
