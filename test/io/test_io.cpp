// The io layer called directly: mesh and cloud readers refuse malformed files with one message naming the file, and
// writers never leave a partial file or destroy an existing one. (The tools' command-line contract for the same cases
// is in test_tools.cpp, Reliability.*.)
#include <pcl_neural_sdf/freehand/tracked_sequence.h>
#include <pcl_neural_sdf/io/atomic_file.h>
#include <pcl_neural_sdf/io/cloud_io.h>
#include <pcl_neural_sdf/io/mesh_file_check.h>
#include <pcl_neural_sdf/io/mesh_io.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <sys/stat.h>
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
  const std::string good = write ("good.obj", kTetra + "vt 0 0\nvn 0 0 1\nf 1/1/1 3/1/1 2/-1/-1\nf 1//1 2//1 4//1\n"
                                              "f 2/1 3/1 4/1\nf\t-4 -1 -2\n");
  EXPECT_EQ (errorOf ([&] { checkObjFile (good); }), "");
  EXPECT_EQ (errorOf ([&] { loadMesh (good); }), "");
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
