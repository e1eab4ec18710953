#pragma once

#include <pcl_neural_sdf/io/tracked_sequence.h>
#include <pcl_neural_sdf/mesh/point_spread.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pcl_neural_sdf
{
/** Eq. 1 for one image point: pixel (x = column, y = row) → the frame that `image_to_frame` maps into (mm). */
inline Eigen::Vector3d
imageToFrame (const Eigen::Matrix4d &image_to_frame, const Eigen::Vector2d &pixel)
{
  return (image_to_frame * Eigen::Vector4d (pixel.x (), pixel.y (), 0, 1)).head<3> ();
}

/** Eq. 1 of the paper: every selected mask pixel v_s = [x, y, 0, 1]ᵀ (x = column, y = row, in pixels)
  * maps to v_t = M_t · M_c · v_s, with M_c = ImageToProbe (pixel spacing in its column norms) and M_t = the frame's
  * ProbeToTracker. In the Reference frame: ImageToReference = ReferenceToTracker⁻¹ · ProbeToTracker · ImageToProbe.
  * Frames whose needed transform is missing or INVALID, or whose image status is INVALID, are skipped and counted. */
class MaskToPointCloud
{
public:
  enum class Frame
  {
    Tracker,
    Reference
  };

  struct Stats
  {
    std::size_t frames_total = 0, frames_used = 0, frames_invalid = 0, frames_skipped_interval = 0;
    std::size_t frames_empty = 0;  ///< used, but no selected pixel
    std::size_t points = 0;
  };

  void setImageToProbe (const Eigen::Matrix4d &m) { image_to_probe_ = m; }
  const Eigen::Matrix4d &getImageToProbe () const { return image_to_probe_; }
  void setCoordinateFrame (Frame f) { frame_ = f; }
  Frame getCoordinateFrame () const { return frame_; }
  /** Use every n-th frame (1 = all). */
  void setFrameInterval (int n) { interval_ = n < 1 ? 1 : n; }
  int getFrameInterval () const { return interval_; }
  /** Only pixels inside [x0, x0+w) × [y0, y0+h); w or h <= 0: the whole image. */
  void setClipRectangle (int x0, int y0, int w, int h) { clip_ = {x0, y0, w, h}; }
  /** A convex probe's fan: pixels within radii [r_min, r_max] of the apex (pixels) and angles [a_min, a_max]
    * (degrees from the image's +y axis, positive towards +x). r_max <= 0 disables it. */
  void setFanMask (double apex_x, double apex_y, double r_min, double r_max, double a_min_deg, double a_max_deg)
  {
    fan_ = {apex_x, apex_y, r_min, r_max, a_min_deg, a_max_deg};
  }
  /** Pixel values that count as the object; empty = any non-zero value. */
  void setLabels (const std::vector<int> &labels) { labels_ = labels; }
  const std::vector<int> &getLabels () const { return labels_; }
  /** Pixels with a value >= `t` count as the object (a soft or intensity mask); 0 = off (labels, else non-zero).
    * Takes precedence over the labels. */
  void setThreshold (int t) { threshold_ = t < 0 ? 0 : t; }
  int getThreshold () const { return threshold_; }

  /** A run of selected pixels along row y: x0 … x1 (inclusive). */
  struct PixelRun
  {
    int y, x0, x1;
  };
  /** One used frame's selected pixels as row runs (rows ascending), with its image-to-output matrix. */
  struct FrameRuns
  {
    std::size_t frame = 0;  ///< index in the sequence
    Eigen::Matrix4d image_to_output = Eigen::Matrix4d::Identity ();
    std::vector<PixelRun> runs;
  };
  /** A sequence's selected pixels as runs: what Eq. 1 maps, in memory that grows with the masks' boundaries (a few
    * runs a row), not with their pixels (10⁸ points for a 240 mm bone: 1.7 GB as a cloud). */
  struct SequenceRuns
  {
    std::vector<FrameRuns> frames;  ///< the used frames, empty ones included
    Stats stats;
    /** fn (const float xyz[3]) for every Eq. 1 point, in compute ()'s order (frames, rows, columns). */
    template <typename Fn>
    void forEachPoint (Fn &&fn) const
    {
      for (const FrameRuns &f : frames)
        for (const PixelRun &r : f.runs)
          for (int x = r.x0; x <= r.x1; ++x)
          {
            float p[3];
            point (f, r.y, x, p);
            fn (p);
          }
    }
    /** measurePointSpread of every Eq. 1 point, from the sampled points and each run's ends: along a row an affine
      * map is monotone in each coordinate, also in floats, so the box, the far points and the non-finite ones are
      * those of every point, the principal extents within float rounding of them. */
    PointSpread spread () const;
    static void point (const FrameRuns &f, int y, int x, float p[3])
    {
      const Eigen::Vector3d v = imageToFrame (f.image_to_output, Eigen::Vector2d (x, y));
      p[0] = float (v.x ());
      p[1] = float (v.y ());
      p[2] = float (v.z ());
    }
  };

  /** The selected pixels of every used frame as runs (frame interval, transforms and image status as compute ()).
    * Throws std::runtime_error on a non-rigid ImageToProbe. */
  SequenceRuns runs (const TrackedSequence &seq) const;
  /** The Eq. 1 points of runs (), as a cloud. Throws std::runtime_error on a non-rigid ImageToProbe. */
  pcl::PointCloud<pcl::PointXYZ>::Ptr compute (const TrackedSequence &seq, Stats *stats = nullptr) const;
  static pcl::PointCloud<pcl::PointXYZ>::Ptr toCloud (const SequenceRuns &runs);

  /** The frame's selected pixels as runs along its rows. */
  std::vector<PixelRun> selectedRuns (const TrackedFrame &f, int width, int height) const;

  /** The frame's selected pixels (labels, clip rectangle, fan) as a width × height row-major mask, 1 = selected. */
  std::vector<std::uint8_t> selectedPixels (const TrackedFrame &f, int width, int height) const;

  /** The image-to-output matrix of one frame, or false when its transforms are not usable. */
  bool frameMatrix (const TrackedFrame &f, Eigen::Matrix4d &image_to_out) const;

private:
  bool selected (int x, int y, std::uint8_t v) const;

  Eigen::Matrix4d image_to_probe_ = Eigen::Matrix4d::Identity ();
  Frame frame_ = Frame::Tracker;
  int interval_ = 1;
  std::vector<int> clip_{0, 0, 0, 0};
  std::vector<double> fan_{0, 0, 0, 0, 0, 0};
  std::vector<int> labels_;
  int threshold_ = 0;
};

/** The number of distinct pixel values over the sequence's frames (1–256; 0 without pixels). A binary mask has 2,
  * a label map a few, an intensity (B-mode) image or a soft probability map many. */
int countGreyLevels (const TrackedSequence &seq);

/** More distinct values than this and a sequence read without -labels or -threshold is taken for an intensity
  * image, not a mask (makeMaskSequence refuses it). */
constexpr int kMaxMaskGreyLevels = 16;

} // namespace pcl_neural_sdf
