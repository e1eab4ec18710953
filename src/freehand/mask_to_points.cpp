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

std::vector<MaskToPointCloud::PixelRun>
MaskToPointCloud::selectedRuns (const TrackedFrame &f, int width, int height) const
{
  std::vector<PixelRun> runs;
  for (int y = 0; y < height; ++y)
  {
    const std::uint8_t *row = f.pixels.data () + std::size_t (y) * width;
    for (int x = 0; x < width; ++x)
      if (selected (x, y, row[x]))
      {
        const int x0 = x;
        while (x + 1 < width && selected (x + 1, y, row[x + 1]))
          ++x;
        runs.push_back ({y, x0, x});
      }
  }
  return runs;
}

MaskToPointCloud::SequenceRuns
MaskToPointCloud::runs (const TrackedSequence &seq) const
{
  if (!isRigid (image_to_probe_, true))
    throw std::runtime_error ("ImageToProbe is degenerate or not a rigid transform with pixel scales");
  SequenceRuns out;
  Stats &st = out.stats;
  st.frames_total = seq.frames.size ();
  for (std::size_t i = 0; i < seq.frames.size (); ++i)
  {
    if (i % interval_ != 0)
    {
      ++st.frames_skipped_interval;
      continue;
    }
    const TrackedFrame &f = seq.frames[i];
    FrameRuns fr;
    if (!frameMatrix (f, fr.image_to_output))
    {
      ++st.frames_invalid;
      continue;
    }
    ++st.frames_used;
    fr.frame = i;
    fr.runs = selectedRuns (f, seq.width, seq.height);
    for (const PixelRun &r : fr.runs)
      st.points += std::size_t (r.x1 - r.x0 + 1);
    st.frames_empty += fr.runs.empty ();
    out.frames.push_back (std::move (fr));
  }
  return out;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr
MaskToPointCloud::toCloud (const SequenceRuns &runs)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  cloud->reserve (runs.stats.points);
  runs.forEachPoint ([&] (const float *p) { cloud->push_back (pcl::PointXYZ (p[0], p[1], p[2])); });
  cloud->width = static_cast<std::uint32_t> (cloud->size ());
  cloud->height = 1;
  return cloud;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr
MaskToPointCloud::compute (const TrackedSequence &seq, Stats *stats) const
{
  const SequenceRuns r = runs (seq);
  if (stats)
    *stats = r.stats;
  return toCloud (r);
}

} // namespace pcl_neural_sdf

namespace pcl_neural_sdf
{
PointSpread
MaskToPointCloud::SequenceRuns::spread () const
{
  const std::size_t count = stats.points;
  // The samples measurePointSpread would take: every step-th point in forEachPoint's order.
  const std::size_t step = PointSpreadMeasure::sampleStep (count);
  std::vector<Eigen::Vector3d> samples;
  std::size_t index = 0;  // of the run's first point
  float p[3];
  for (const FrameRuns &f : frames)
    for (const PixelRun &r : f.runs)
    {
      const std::size_t n = std::size_t (r.x1 - r.x0 + 1);
      for (std::size_t k = (step - index % step) % step; k < n; k += step)
      {
        point (f, r.y, r.x0 + int (k), p);
        PointSpreadMeasure::sample (samples, p);
      }
      index += n;
    }
  const bool none = samples.empty ();
  PointSpreadMeasure m (count, std::move (samples));
  if (none)
    return m.result ();
  float q[3];
  for (const FrameRuns &f : frames)
    for (const PixelRun &r : f.runs)
    {
      point (f, r.y, r.x0, p);
      point (f, r.y, r.x1, q);
      if (m.within (p) && m.within (q))
      {
        m.add (p);
        if (r.x1 != r.x0)
          m.add (q);
      }
      else  // a run with a far or non-finite end: each of its points counted
        for (int x = r.x0; x <= r.x1; ++x)
        {
          point (f, r.y, x, p);
          m.add (p);
        }
    }
  return m.result ();
}
} // namespace pcl_neural_sdf
