// pcl::VoxelGridOccupancy: counts, centres, speckle components, boundary voxels.
#include "test_shapes.h"
#include "test_support.h"

#include <pcl_neural_sdf/evaluation/mesh_topology.h>
#include <pcl_neural_sdf/filters/voxel_occupancy.h>
#include <pcl_neural_sdf/freehand/majority_occupancy.h>
#include <pcl_neural_sdf/freehand/mask_to_points.h>
#include <pcl_neural_sdf/freehand/tracking_jumps.h>
#include <pcl_neural_sdf/io/plus_config.h>
#include <pcl_neural_sdf/io/png_sequence.h>
#include <pcl_neural_sdf/io/tracked_sequence.h>
#include <pcl_neural_sdf/meshing/iso_surface.h>
#include <pcl_neural_sdf/simulation/sweep_simulator.h>

#include <gtest/gtest.h>

#include <pcl/conversions.h>
#include <pcl/io/vtk_lib_io.h>
#include <Eigen/Geometry>

#include <cctype>
#include <cstdio>
#include <fstream>
#include <random>
#include <set>
#include <tuple>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

using namespace pcl_neural_sdf;
using namespace test_support;

TEST (VoxelFilter, CountsCentresMinimumAndBoundary)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr c (new pcl::PointCloud<pcl::PointXYZ>);
  // Three points in voxel (0,0,0) of a 0.5 grid at origin (0,0,0), one in voxel (2,0,0).
  c->push_back (pcl::PointXYZ (0.1f, 0.1f, 0.1f));
  c->push_back (pcl::PointXYZ (0.4f, 0.2f, 0.3f));
  c->push_back (pcl::PointXYZ (0.2f, 0.45f, 0.01f));
  c->push_back (pcl::PointXYZ (1.2f, 0.3f, 0.3f));
  pcl::VoxelGridOccupancy<pcl::PointXYZ> vg;
  vg.setInputCloud (c);
  vg.setLeafSize (0.5);
  pcl::PointCloud<pcl::PointXYZ> out;
  vg.filter (out);
  ASSERT_EQ (out.size (), 2u);
  EXPECT_NEAR (out[0].x, 0.25f, 1e-6);
  EXPECT_NEAR (out[0].y, 0.25f, 1e-6);
  EXPECT_NEAR (out[1].x, 1.25f, 1e-6);
  const auto &v = vg.getOccupancy ();
  std::uint32_t total = 0, max = 0;
  for (auto n : v.counts)
  {
    total += n;
    max = std::max (max, n);
  }
  EXPECT_EQ (total, 4u);
  EXPECT_EQ (max, 3u);
  vg.setMinimumCount (2);
  vg.filter (out);
  EXPECT_EQ (out.size (), 1u);
  // A fixed origin shifts the grid.
  vg.setMinimumCount (1);
  vg.setGridOrigin (Eigen::Vector3d (0.25, 0, 0));
  vg.filter (out);
  EXPECT_NEAR (out[0].x, 0.0f, 1e-6);  // voxel [-0.25, 0.25) holds x = 0.1 and 0.2
}

TEST (VoxelFilter, SmallComponentsAreSpeckleAndDropped)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr c (new pcl::PointCloud<pcl::PointXYZ>);
  for (int i = 0; i < 6; ++i)  // a 6x6x6 block of 1 mm voxels: the object
    for (int j = 0; j < 6; ++j)
      for (int k = 0; k < 6; ++k)
        c->push_back (pcl::PointXYZ (i + 0.5f, j + 0.5f, k + 0.5f));
  c->push_back (pcl::PointXYZ (20.5f, 0.5f, 0.5f));  // a 2-voxel blob, diagonal neighbours (26-connected)
  c->push_back (pcl::PointXYZ (21.5f, 1.5f, 1.5f));
  c->push_back (pcl::PointXYZ (0.5f, 30.5f, 0.5f));  // a single voxel
  c->push_back (pcl::PointXYZ (6.5f, 6.5f, 6.5f));   // touches the block's corner: part of it
  pcl::VoxelGridOccupancy<pcl::PointXYZ> vg;
  vg.setInputCloud (c);
  vg.setLeafSize (1.0);
  pcl::PointCloud<pcl::PointXYZ> out;
  vg.filter (out);
  EXPECT_EQ (out.size (), 216u + 4u);
  vg.setMinimumComponentSize (3);
  vg.filter (out);
  EXPECT_EQ (out.size (), 217u);
  for (const auto &p : out)
    EXPECT_LT (p.x, 7.0f);
  std::uint32_t total = 0;  // the occupancy (for the ISO-surface) is cleaned too
  for (auto n : vg.getOccupancy ().counts)
    total += n;
  EXPECT_EQ (total, 217u);
  vg.setMinimumComponentSize (218);  // larger than everything: nothing is left
  vg.filter (out);
  EXPECT_TRUE (out.empty ());
}

namespace
{
/** The small components' voxels by a voxel-by-voxel flood of 26 neighbours: the oracle for the labelling by runs. */
std::vector<std::uint32_t>
floodedWithoutSmallComponents (const OccupancyVolume &v, std::uint32_t min_count, std::size_t min_voxels)
{
  std::vector<std::uint32_t> counts = v.counts;
  std::vector<char> seen (counts.size (), 0);
  for (std::size_t start = 0; start < counts.size (); ++start)
  {
    if (seen[start] || counts[start] < min_count)
      continue;
    std::vector<std::size_t> component, stack (1, start);
    seen[start] = 1;
    while (!stack.empty ())
    {
      const std::size_t c = stack.back ();
      stack.pop_back ();
      component.push_back (c);
      const int i = int (c % v.dims.x ()), j = int ((c / v.dims.x ()) % v.dims.y ()), k = int (c / (std::size_t (v.dims.x ()) * v.dims.y ()));
      for (int dk = -1; dk <= 1; ++dk)
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di)
            if (v.count (i + di, j + dj, k + dk) >= min_count && min_count > 0)
            {
              const std::size_t n = v.index (i + di, j + dj, k + dk);
              if (!seen[n])
              {
                seen[n] = 1;
                stack.push_back (n);
              }
            }
    }
    if (component.size () < min_voxels)
      for (const std::size_t c : component)
        counts[c] = 0;
  }
  return counts;
}
} // namespace

TEST (VoxelFilter, SmallComponentsByRunsAreThoseOfAFloodOfEveryVoxel)
{
  // Random volumes of several densities (blobs joined by edges and corners only, lines of one voxel, runs against
  // the volume's faces): the voxels emptied by the labelling by runs are those a 26-neighbour flood empties.
  std::mt19937 rng (7);
  for (const double density : {0.05, 0.2, 0.35, 0.6})
    for (const std::size_t min_voxels : {2u, 5u, 40u})
    {
      OccupancyVolume v;
      v.dims = Eigen::Vector3i (23, 17, 11);
      v.counts.assign (std::size_t (v.dims.prod ()), 0);
      std::bernoulli_distribution on (density);
      std::uniform_int_distribution<std::uint32_t> count (1, 3);
      for (auto &c : v.counts)
        c = on (rng) ? count (rng) : 0;
      const std::vector<std::uint32_t> expected = floodedWithoutSmallComponents (v, 2, min_voxels);
      std::size_t emptied = 0;
      for (std::size_t i = 0; i < expected.size (); ++i)
        emptied += expected[i] != v.counts[i];
      EXPECT_EQ (v.removeSmallComponents (2, min_voxels), emptied) << "density " << density << ", " << min_voxels << " voxels";
      EXPECT_EQ (v.counts, expected) << "density " << density << ", " << min_voxels << " voxels";
    }
}

TEST (VoxelFilter, SurfacePointCloudHasNoInteriorVoxels)
{
  // A solid ball on a 0.5 mm lattice: boundary voxels are exactly the occupied ones with an empty 6-neighbour.
  pcl::PointCloud<pcl::PointXYZ>::Ptr c (new pcl::PointCloud<pcl::PointXYZ>);
  for (float x = -5; x <= 5; x += 0.25f)
    for (float y = -5; y <= 5; y += 0.25f)
      for (float z = -5; z <= 5; z += 0.25f)
        if (x * x + y * y + z * z <= 16.f)
          c->push_back (pcl::PointXYZ (x, y, z));
  pcl::VoxelGridOccupancy<pcl::PointXYZ> vg;
  vg.setInputCloud (c);
  vg.setLeafSize (0.5);
  pcl::PointCloud<pcl::PointXYZ> vpc, spc;
  vg.filter (vpc);
  vg.setBoundaryOnly (true);
  vg.filter (spc);
  EXPECT_LT (spc.size (), vpc.size () / 2);
  EXPECT_GT (spc.size (), 0u);
  // Every SPC voxel has a 6-neighbour outside the VPC; every VPC voxel without one is absent from the SPC.
  std::set<std::tuple<int, int, int>> full, surface;
  auto key = [] (const pcl::PointXYZ &p) {
    return std::make_tuple (int (std::floor (p.x / 0.5f)), int (std::floor (p.y / 0.5f)), int (std::floor (p.z / 0.5f)));
  };
  for (const auto &p : vpc)
    full.insert (key (p));
  for (const auto &p : spc)
    surface.insert (key (p));
  for (const auto &k : full)
  {
    const auto [i, j, l] = k;
    const bool open = !full.count ({i - 1, j, l}) || !full.count ({i + 1, j, l}) || !full.count ({i, j - 1, l}) ||
                      !full.count ({i, j + 1, l}) || !full.count ({i, j, l - 1}) || !full.count ({i, j, l + 1});
    EXPECT_EQ (open, surface.count (k) == 1);
  }
  const std::string vti = tempPath ("occ.vti"), mha = tempPath ("occ.mha");
  vg.getOccupancy ().write (vti);
  vg.getOccupancy ().write (mha);
  EXPECT_TRUE (exists (vti));
  EXPECT_TRUE (exists (mha));
  EXPECT_THROW (vg.getOccupancy ().write (tempPath ("occ.nii")), std::runtime_error);
}
