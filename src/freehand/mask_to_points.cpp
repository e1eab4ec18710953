#include <pcl_neural_sdf/freehand/mask_to_points.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pcl_neural_sdf
{
bool
MaskToPointCloud::frameMatrix (const TrackedFrame &f, Eigen::Matrix4d &m) const
{
  if (!f.image_ok)
    return false;
  const Eigen::Matrix4d *p2t = f.validTransform ("ProbeToTracker");
  if (frame_ == Frame::Tracker)
  {
    if (!p2t)
      return false;
    m = *p2t * image_to_probe_;
    return true;
  }
  if (const Eigen::Matrix4d *i2r = f.validTransform ("ImageToReference"))
  {
    m = *i2r;
    return true;
  }
  const Eigen::Matrix4d *r2t = f.validTransform ("ReferenceToTracker");
  if (!p2t || !r2t)
    return false;
  m = r2t->inverse () * *p2t * image_to_probe_;
  return true;
}

bool
MaskToPointCloud::selected (int x, int y, std::uint8_t v) const
{
  if (threshold_ > 0)
  {
    if (v < threshold_)
      return false;
  }
  else if (v == 0 && labels_.empty ())
    return false;
  else if (!labels_.empty () && std::find (labels_.begin (), labels_.end (), int (v)) == labels_.end ())
    return false;
  if (clip_[2] > 0 && clip_[3] > 0 && (x < clip_[0] || y < clip_[1] || x >= clip_[0] + clip_[2] || y >= clip_[1] + clip_[3]))
    return false;
  if (fan_[3] > 0)
  {
    const double dx = x - fan_[0], dy = y - fan_[1];
    const double r = std::hypot (dx, dy), a = std::atan2 (dx, dy) * 180.0 / M_PI;
    if (r < fan_[2] || r > fan_[3] || a < fan_[4] || a > fan_[5])
      return false;
  }
  return true;
}

int
countGreyLevels (const TrackedSequence &seq)
{
  bool seen[256] = {};
  int levels = 0;
  for (const auto &f : seq.frames)
  {
    for (const std::uint8_t v : f.pixels)
      if (!seen[v])
      {
        seen[v] = true;
        ++levels;
      }
    if (levels == 256)
      break;
  }
  return levels;
}

std::vector<std::uint8_t>
MaskToPointCloud::selectedPixels (const TrackedFrame &f, int width, int height) const
{
  std::vector<std::uint8_t> s (std::size_t (width) * height, 0);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      s[std::size_t (y) * width + x] = selected (x, y, f.pixels[std::size_t (y) * width + x]);
  return s;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr
MaskToPointCloud::compute (const TrackedSequence &seq, Stats *stats) const
{
  if (!isRigid (image_to_probe_, true))
    throw std::runtime_error ("ImageToProbe is degenerate or not a rigid transform with pixel scales");
  Stats st;
  st.frames_total = seq.frames.size ();
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  for (std::size_t i = 0; i < seq.frames.size (); ++i)
  {
    if (i % interval_ != 0)
    {
      ++st.frames_skipped_interval;
      continue;
    }
    const TrackedFrame &f = seq.frames[i];
    Eigen::Matrix4d m;
    if (!frameMatrix (f, m))
    {
      ++st.frames_invalid;
      continue;
    }
    ++st.frames_used;
    const std::size_t before = cloud->size ();
    const auto sel = selectedPixels (f, seq.width, seq.height);
    for (int y = 0; y < seq.height; ++y)
      for (int x = 0; x < seq.width; ++x)
        if (sel[std::size_t (y) * seq.width + x])
        {
          const Eigen::Vector3d v = imageToFrame (m, Eigen::Vector2d (x, y));
          cloud->push_back (pcl::PointXYZ (float (v.x ()), float (v.y ()), float (v.z ())));
        }
    st.frames_empty += (cloud->size () == before);
  }
  cloud->width = static_cast<std::uint32_t> (cloud->size ());
  cloud->height = 1;
  st.points = cloud->size ();
  if (stats)
    *stats = st;
  return cloud;
}

} // namespace pcl_neural_sdf
