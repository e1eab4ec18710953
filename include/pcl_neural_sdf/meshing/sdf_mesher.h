#pragma once

#include <pcl/PolygonMesh.h>

#include <Eigen/Core>

#include <cstddef>
#include <functional>
#include <vector>

namespace pcl_neural_sdf
{
/** Extracts the iso-surface of an implicit field with VTK's marching cubes (flying edges) on a grid of cubic
  * voxels over a box, evaluating the field coarse-to-fine: a coarse grid everywhere, then at each finer level only
  * in cells near the surface (a sign change, or |f − iso| under band_factor × the cell diagonal); elsewhere the
  * finer values are interpolated. A 256³ grid costs a few per cent of 16.7 M evaluations. The triangles come out
  * welded and oriented outward (towards f > iso). */
class SdfMesher
{
public:
  /** Evaluates n points (xyz row-major, in the field's coordinates) into n values. */
  using BatchEvaluator = std::function<void (const float *xyz, std::size_t n, float *values)>;

  struct Report
  {
    int dims[3] = {0, 0, 0};
    double voxel_size = 0;              ///< in the field's coordinates
    std::size_t evaluations = 0;        ///< field evaluations over all levels
    std::vector<std::size_t> evaluations_per_level;
    double evaluation_s = 0, marching_s = 0;
    std::size_t cavities_filled = 0;    ///< enclosed pockets of f > iso turned inside (setFillCavities)
    std::size_t cavity_nodes = 0;       ///< grid nodes they held
    std::size_t pieces_removed = 0;     ///< closed pieces under the minimum volume (setMinPieceVolume)
    std::size_t piece_faces_removed = 0;
  };

  void setResolution (int r) { resolution_ = r; }
  int getResolution () const { return resolution_; }
  void setIsoLevel (double iso) { iso_ = iso; }
  double getIsoLevel () const { return iso_; }
  void setBandFactor (double f) { band_factor_ = f; }
  double getBandFactor () const { return band_factor_; }
  /** Use a dense grid (every node evaluated) instead of coarse-to-fine; for checks. */
  void setDense (bool dense) { dense_ = dense; }
  bool getDense () const { return dense_; }
  void setCloseAtBoundary (bool c) { close_at_boundary_ = c; }
  bool getCloseAtBoundary () const { return close_at_boundary_; }
  /** Fill the field's cavities before marching: every region of f > iso that does not reach the box border (an
    * inward-facing closed shell inside the solid) is turned inside, so each surface bounds the outside. Off by
    * default: the field as it is. */
  void setFillCavities (bool f) { fill_cavities_ = f; }
  bool getFillCavities () const { return fill_cavities_; }
  /** Remove the mesh's closed pieces that enclose less than `v` (output units cubed; 0 = keep all) after marching:
    * crumbs below what the input resolves. */
  void setMinPieceVolume (double v) { min_piece_volume_ = v; }
  double getMinPieceVolume () const { return min_piece_volume_; }
  /** Vertices are written as v·output_scale + output_offset (e.g. normalised → input frame). */
  void setOutputTransform (double scale, const Eigen::Vector3d &offset)
  {
    out_scale_ = scale;
    out_offset_ = offset;
  }

  /** Meshes the box [box_min, box_max]; `resolution` cells along its largest extent. */
  void extract (const BatchEvaluator &field, const Eigen::Vector3d &box_min, const Eigen::Vector3d &box_max,
                pcl::PolygonMesh &mesh, Report *report = nullptr) const;

private:
  int resolution_ = 256;
  double iso_ = 0.0;
  double band_factor_ = 1.5;
  bool dense_ = false;
  bool close_at_boundary_ = true;
  bool fill_cavities_ = false;
  double min_piece_volume_ = 0.0;
  double out_scale_ = 1.0;
  Eigen::Vector3d out_offset_ = Eigen::Vector3d::Zero ();
};

} // namespace pcl_neural_sdf
