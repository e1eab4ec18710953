#include <pcl_neural_sdf/evaluation/contour_overlap.h>
#include <pcl_neural_sdf/evaluation/surface_distance.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace pcl_neural_sdf
{
std::vector<std::uint8_t>
rasteriseCrossSection (const pcl::PolygonMesh &mesh, const Eigen::Matrix4d &image_to_mesh, int width, int height)
{
  return rasteriseCrossSection (TriangleMesh::fromPolygonMesh (mesh), image_to_mesh, width, height);
}

std::vector<std::uint8_t>
rasteriseCrossSection (const TriangleMesh &m, const Eigen::Matrix4d &image_to_mesh, int width, int height)
{
  const pcl::PointCloud<pcl::PointXYZ> &v = m.vertices;
  // Mesh → image coordinates (x, y in pixels; w = 0 on the image plane, in units of the third column).
  const Eigen::Matrix4d to_image = image_to_mesh.inverse ();
  std::vector<Eigen::Vector3d> q (v.size ());
  for (std::size_t i = 0; i < v.size (); ++i)
    q[i] = (to_image * Eigen::Vector4d (v[i].x, v[i].y, v[i].z, 1.0)).head<3> ();
  struct Segment
  {
    Eigen::Vector2d a, b;
  };
  std::vector<Segment> segments;
  for (const auto &f : m.faces)
  {
    const Eigen::Vector3d *p[3] = {&q[f[0]], &q[f[1]], &q[f[2]]};
    // Vertices exactly on the plane count as above it, so every crossing is found once.
    bool above[3];
    int n_above = 0;
    for (int c = 0; c < 3; ++c)
      n_above += above[c] = (*p[c]).z () >= 0;
    if (n_above == 0 || n_above == 3)
      continue;
    Eigen::Vector2d pts[2];
    int k = 0;
    for (int c = 0; c < 3 && k < 2; ++c)
    {
      const Eigen::Vector3d &a = *p[c], &b = *p[(c + 1) % 3];
      if (above[c] == above[(c + 1) % 3])
        continue;
      const double t = a.z () / (a.z () - b.z ());
      pts[k++] = (a + t * (b - a)).head<2> ();
    }
    if (k == 2)
      segments.push_back ({pts[0], pts[1]});
  }
  std::vector<std::uint8_t> out (std::size_t (width) * height, 0);
  std::vector<double> xs;
  for (int y = 0; y < height; ++y)
  {
    xs.clear ();
    for (const auto &s : segments)
    {
      // Half-open rule on y so a vertex shared by two segments is counted once.
      const double y0 = s.a.y (), y1 = s.b.y ();
      if ((y0 <= y && y1 > y) || (y1 <= y && y0 > y))
        xs.push_back (s.a.x () + (y - y0) / (y1 - y0) * (s.b.x () - s.a.x ()));
    }
    std::sort (xs.begin (), xs.end ());
    for (std::size_t i = 0; i + 1 < xs.size (); i += 2)
    {
      const int x0 = std::max (0, int (std::ceil (xs[i]))), x1 = std::min (width - 1, int (std::ceil (xs[i + 1])) - 1);
      for (int x = x0; x <= x1; ++x)
        out[std::size_t (y) * width + x] = 1;
    }
  }
  return out;
}

ContourOverlapReport
contourOverlap (const pcl::PolygonMesh &mesh, const TrackedSequence &seq, const MaskToPointCloud &mapper)
{
  const TriangleMesh triangles = TriangleMesh::fromPolygonMesh (mesh);  // decoded once for every frame
  ContourOverlapReport r;
  std::size_t inter = 0, uni = 0, sum = 0;
  std::size_t counted = 0;
  for (std::size_t i = 0; i < seq.frames.size (); ++i)
  {
    Eigen::Matrix4d m;
    if (!mapper.frameMatrix (seq.frames[i], m))
      continue;
    const auto a = rasteriseCrossSection (triangles, m, seq.width, seq.height);
    // The reference mask: exactly the pixels Eq. 1 would use (labels, clip rectangle, fan).
    const auto b = mapper.selectedPixels (seq.frames[i], seq.width, seq.height);
    FrameOverlap f;
    f.frame = i;
    for (std::size_t k = 0; k < a.size (); ++k)
    {
      f.mesh_pixels += a[k];
      f.mask_pixels += b[k];
      f.intersection += a[k] & b[k];
    }
    const std::size_t u = f.mesh_pixels + f.mask_pixels - f.intersection;
    f.iou = u ? double (f.intersection) / u : 1.0;
    f.dice = (f.mesh_pixels + f.mask_pixels) ? 2.0 * f.intersection / (f.mesh_pixels + f.mask_pixels) : 1.0;
    inter += f.intersection;
    uni += u;
    sum += f.mesh_pixels + f.mask_pixels;
    if (u)
    {
      r.mean_iou += f.iou;
      r.mean_dice += f.dice;
      ++counted;
    }
    r.frames.push_back (f);
  }
  r.iou = uni ? double (inter) / uni : 1.0;
  r.dice = sum ? 2.0 * inter / sum : 1.0;
  if (counted)
  {
    r.mean_iou /= counted;
    r.mean_dice /= counted;
  }
  return r;
}
} // namespace pcl_neural_sdf
