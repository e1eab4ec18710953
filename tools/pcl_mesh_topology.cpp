// pcl_mesh_topology: components, Euler characteristic, genus, boundary loops, manifoldness, area and volume.
#include "cli/neural_options.h"

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <numeric>

using namespace pcl_neural_sdf;
using namespace pcl_neural_sdf::cli;

namespace
{
std::vector<OptionDoc>
optionDocs ()
{
  return {numberOption ("-weld", 0, "weld vertices closer than this (mesh units) first; 0 = identical positions only", 0, 1e6),
          integerOption ("-largest", 0, "with -o: keep the N largest components (by faces) of the one mesh given; 0 = all", 0, 1e9),
          {"-o", true, "", "write the (-largest) mesh here (.ply, .stl, .obj, .vtk), welded"},
          spaceOptionDoc (),
          {"-table", true, "", "write the result as a CSV table, one row per mesh (3D Slicer loads it as a table)"},
          {"-json", true, "", "write the result as JSON"},
          {"-h", false, "", "this help"}};
}

int
run (const CommandLine &args)
{
  const auto &files = args.positional ();
  if (files.empty ())
    throw ToolError ("expected at least one mesh (see -h)");
  double weld = 0;
  int largest = 0;
  std::string json_path, out_path, table, space = "none";
  args.get ("-weld", weld);
  args.get ("-json", json_path);
  args.get ("-largest", largest);
  args.get ("-o", out_path);
  args.get ("-table", table);
  args.get ("-space", space);
  if (!table.empty ())
    checkWritable (table, {".csv"});
  if (!out_path.empty () && files.size () != 1)
    throw ToolError ("-o takes one mesh, got " + std::to_string (files.size ()));
  if (largest > 0 && out_path.empty ())
    throw ToolError ("-largest needs -o (where to write the components kept)");
  if (!json_path.empty ())
    checkWritable (json_path, {".json"});
  if (!out_path.empty ())
    checkWritable (out_path, meshExtensions ());
  Json all;
  std::ostringstream csv;
  csv << "mesh,vertices,faces,components,euler_characteristic,genus,boundary_loops,watertight,area,volume\n";
  std::printf ("%-40s %8s %8s %6s %6s %6s %8s %10s %12s %12s\n", "mesh", "V", "F", "comp", "chi", "genus", "b-loops",
               "watertight", "area", "volume");
  for (const auto &f : files)
  {
    pcl::PolygonMesh mesh = loadMesh (f);
    MeshTopology t;
    try
    {
      if (!out_path.empty ())
        mesh = largest > 0 ? largestComponents (mesh, std::size_t (largest), weld) : weldMesh (mesh, weld);
      t = computeMeshTopology (mesh, weld);
    }
    catch (const std::exception &e)
    {
      throw ToolError (f + ": " + e.what ());
    }
    std::printf ("%-40s %8zu %8zu %6zu %6ld %6ld %8zu %10s %12.3f %12.3f\n", f.c_str (), t.vertices, t.faces, t.components,
                 t.euler_characteristic, t.genus, t.boundary_loops, t.watertight ? "yes" : "no", t.area, t.volume);
    if (t.components > 1)
    {
      std::vector<std::size_t> order (t.components);
      std::iota (order.begin (), order.end (), 0);
      std::sort (order.begin (), order.end (), [&] (std::size_t a, std::size_t b) { return t.component_faces[a] > t.component_faces[b]; });
      std::printf ("  components by size (faces, genus):");
      for (std::size_t i = 0; i < std::min<std::size_t> (order.size (), 8); ++i)
        std::printf (" (%zu, %ld)", t.component_faces[order[i]], t.component_genus[order[i]]);
      std::printf ("%s\n", order.size () > 8 ? " ..." : "");
    }
    if (t.non_manifold_edges || t.non_manifold_vertices || !t.consistently_oriented)
      std::printf ("  %zu non-manifold edges, %zu non-manifold vertices, orientation %s\n", t.non_manifold_edges,
                   t.non_manifold_vertices, t.consistently_oriented ? "consistent" : "INCONSISTENT");
    Json j;
    addTopologyJson (j, t);
    j.set ("euler_characteristic", t.euler_characteristic)
        .set ("boundary_loops", t.boundary_loops)
        .set ("boundary_edges", t.boundary_edges)
        .set ("non_manifold_edges", t.non_manifold_edges)
        .set ("non_manifold_vertices", t.non_manifold_vertices)
        .set ("consistently_oriented", t.consistently_oriented)
        .set ("welded_vertices", t.welded_vertices)
        .set ("area", t.area)
        .set ("volume", t.volume);
    all.set (f, j);
    csv << '"' << f << "\"," << t.vertices << "," << t.faces << "," << t.components << "," << t.euler_characteristic << ","
        << t.genus << "," << t.boundary_loops << "," << (t.watertight ? "yes" : "no") << "," << t.area << "," << t.volume << "\n";
    if (!out_path.empty ())
    {
      saveMesh (out_path, mesh, space);
      std::fprintf (stderr, "Wrote %s (%s)\n", out_path.c_str (),
                    largest > 0 ? ("its " + std::to_string (largest) + " largest component(s)").c_str () : "welded");
    }
  }
  if (!json_path.empty ())
    saveJson (json_path, all);
  if (!table.empty ())
    saveText (table, csv.str ());
  return 0;
}
} // namespace

int
main (int argc, char **argv)
{
  const ToolHelp help{"Mesh topology: vertices are welded, degenerate triangles dropped; components by union-find over faces;\n"
                      "chi = V - E + F per component = 2 - 2g - b (b boundary loops) gives the genus g.",
                      {"MESH.{ply,stl,obj,vtk} [MESH2 ...] [options]"},
                      "",
                      optionDocs (),
                      "Ultrasound.Surface reconstruction",
                      "Mesh topology (pcl_mesh_topology)",
                      {{"mesh", "Mesh", "the mesh whose components, Euler characteristic and genus are counted", "geometry", false,
                        ".vtk,.ply,.stl,.obj"}}};
  return toolMain (argc, argv, "pcl_mesh_topology", help, run);
}
