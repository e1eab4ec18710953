// What a PCL user would pick instead on a surface cloud: pcl::Poisson, with the cloud's own normals or normals
// estimated by pcl::NormalEstimation (k neighbours) and oriented towards the outside of the bounding box's centre —
// the comparison of docs/benchmarks.md, "Surface clouds". A benchmark helper, not a tool.
//
//   poisson_reference cloud.xyz out.ply [-depth 8] [-k 20]     (x y z, or x y z nx ny nz: then those normals)
#include <pcl_neural_sdf/io/mesh_io.h>

#include <pcl/features/normal_3d.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/surface/poisson.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

int
main (int argc, char **argv)
{
  if (argc < 3)
  {
    std::fprintf (stderr, "usage: %s cloud.xyz out.ply [-depth 8] [-k 20]\n", argv[0]);
    return 1;
  }
  int depth = 8, k = 20;
  for (int i = 3; i + 1 < argc; i += 2)
    (std::string (argv[i]) == "-depth" ? depth : k) = std::atoi (argv[i + 1]);
  pcl::PointCloud<pcl::PointNormal>::Ptr cloud (new pcl::PointCloud<pcl::PointNormal>);
  std::ifstream in (argv[1]);
  std::string line;
  bool normals = true;
  while (std::getline (in, line))
  {
    std::istringstream s (line);
    pcl::PointNormal p;
    if (!(s >> p.x >> p.y >> p.z))
      continue;
    normals = normals && bool (s >> p.normal_x >> p.normal_y >> p.normal_z);
    cloud->push_back (p);
  }
  const auto t0 = std::chrono::steady_clock::now ();
  if (!normals)
  {
    pcl::PointCloud<pcl::PointXYZ>::Ptr xyz (new pcl::PointCloud<pcl::PointXYZ>);
    Eigen::Vector4f centre = Eigen::Vector4f::Zero ();
    for (const auto &p : *cloud)
    {
      xyz->push_back (pcl::PointXYZ (p.x, p.y, p.z));
      centre += Eigen::Vector4f (p.x, p.y, p.z, 0) / float (cloud->size ());
    }
    pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
    ne.setInputCloud (xyz);
    ne.setSearchMethod (pcl::search::KdTree<pcl::PointXYZ>::Ptr (new pcl::search::KdTree<pcl::PointXYZ>));
    ne.setKSearch (k);
    ne.setViewPoint (centre[0], centre[1], centre[2]);
    pcl::PointCloud<pcl::Normal> n;
    ne.compute (n);
    for (std::size_t i = 0; i < cloud->size (); ++i)  // towards the centre, flipped: outward for a star-shaped object
    {
      (*cloud)[i].normal_x = -n[i].normal_x;
      (*cloud)[i].normal_y = -n[i].normal_y;
      (*cloud)[i].normal_z = -n[i].normal_z;
    }
  }
  pcl::Poisson<pcl::PointNormal> poisson;
  poisson.setDepth (depth);
  poisson.setInputCloud (cloud);
  pcl::PolygonMesh mesh;
  poisson.reconstruct (mesh);
  const double s = std::chrono::duration<double> (std::chrono::steady_clock::now () - t0).count ();
  pcl_neural_sdf::saveMesh (argv[2], mesh);
  std::fprintf (stderr, "Poisson depth %d (%s normals): %zu triangles, %.2f s\n", depth, normals ? "given" : "estimated",
                mesh.polygons.size (), s);
  return 0;
}
