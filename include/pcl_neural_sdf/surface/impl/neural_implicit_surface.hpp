#pragma once

#include <pcl_neural_sdf/surface/neural_implicit_surface.h>

#include <pcl/conversions.h>
#include <pcl/point_types.h>

#include <chrono>
#include <cmath>

template <typename PointInT>
pcl::NeuralImplicitSurface<PointInT>::NeuralImplicitSurface ()
{
  setPreset ("auto");  // SdfPresets: the grid on a CPU, small_network where the cloud encloses nothing
  // The learner builds its own kd-trees on the normalised cloud; no search method is needed from the base.
  this->check_tree_ = false;
}

template <typename PointInT> void
pcl::NeuralImplicitSurface<PointInT>::setPreset (const std::string &name)
{
  const std::string device = options_.device;
  options_ = pcl_neural_sdf::SdfPresets::get (name, device);
  fallback_.reset ();
  if (const auto f = pcl_neural_sdf::SdfPresets::fallbackOptions (name, device))
    setFallbackOptions (*f);
}

template <typename PointInT> pcl_neural_sdf::PointMatrix
pcl::NeuralImplicitSurface<PointInT>::inputMatrix () const
{
  const auto &idx = *indices_;
  pcl_neural_sdf::PointMatrix m (idx.size (), 3);
  std::size_t bad = 0;
  for (std::size_t i = 0; i < idx.size (); ++i)
  {
    const PointInT &p = (*input_)[idx[i]];
    bad += !(std::isfinite (p.x) && std::isfinite (p.y) && std::isfinite (p.z));
    m.row (i) << p.x, p.y, p.z;
  }
  if (bad > 0)
    throw pcl_neural_sdf::ReconstructionError ("the input cloud has " + std::to_string (bad) +
                                               " non-finite (NaN/Inf) points; remove them first (pcl::removeNaNFromPointCloud)");
  return m;
}

template <typename PointInT> pcl_neural_sdf::PointMatrix
pcl::NeuralImplicitSurface<PointInT>::inputNormals () const
{
  pcl_neural_sdf::PointMatrix m;
  if constexpr (pcl::traits::has_normal_v<PointInT>)
    if (use_normals_)
    {
      const auto &idx = *indices_;
      m.resize (Eigen::Index (idx.size ()), 3);
      for (std::size_t i = 0; i < idx.size (); ++i)
      {
        const PointInT &p = (*input_)[idx[i]];
        m.row (Eigen::Index (i)) << p.normal_x, p.normal_y, p.normal_z;
      }
    }
  return m;
}

template <typename PointInT> void
pcl::NeuralImplicitSurface<PointInT>::reconstruct (PolygonMesh &output)
{
  // As SurfaceReconstruction::reconstruct (its header, its empty mesh where initCompute fails; no search tree: none
  // is used), less the copy and the reserve.
  output.header = input_->header;
  if (!this->initCompute ())
  {
    output.cloud.width = output.cloud.height = 0;
    output.cloud.data.clear ();
    output.polygons.clear ();
    return;
  }
  output.polygons.clear ();
  performReconstruction (output);
  this->deinitCompute ();
}

template <typename PointInT> void
pcl::NeuralImplicitSurface<PointInT>::performReconstruction (PolygonMesh &output)
{
  fallback_reason_.clear ();
  trim_report_ = pcl_neural_sdf::MeshTrimReport ();
  projection_report_ = pcl_neural_sdf::MeshProjectionReport ();
  try
  {
    options_.validate ();
    pcl_neural_sdf::PointMatrix pts;
    if (train_)
    {
      const pcl_neural_sdf::PointMatrix normals = inputNormals ();
      pcl_neural_sdf::SdfTrainer trainer (options_);
      trainer.setProgressCallback (callback_, callback_interval_);
      // The trainer is handed its own copy of the points and frees it once normalised (a large cloud held once while
      // the field learns); the trimming and the projection read them again after.
      try
      {
        field_ = normals.rows () ? trainer.train (inputMatrix (), normals, &training_report_)
                                 : trainer.train (inputMatrix (), &training_report_);
      }
      catch (const pcl_neural_sdf::EnclosesNoVolume &e)
      {
        // A cloud without an inside (a surface scan with holes): the grid has no warm start, a network learns it.
        if (!fallback_)
          throw;
        fallback_->validate ();
        fallback_reason_ = e.what ();
        trainer.setOptions (*fallback_);
        field_ = trainer.train (inputMatrix (), &training_report_);
      }
      pts = inputMatrix ();
    }
    else if (field_.empty ())
      throw pcl_neural_sdf::ReconstructionError ("training is disabled but no field was set (setField)");
    const auto t0 = std::chrono::steady_clock::now ();
    pcl_neural_sdf::meshField (field_, getOptionsUsed (), output, &meshing_report_);
    if (train_)  // the points a loaded field was learned from are not known
    {
      trim_report_ = pcl_neural_sdf::trimToData (field_, getOptionsUsed ().meshing, pts, output);
      projection_report_ = pcl_neural_sdf::projectToData (getOptionsUsed ().meshing, training_report_,
                                                          getOptionsUsed ().threads, pts, output);
    }
    meshing_s_ = std::chrono::duration<double> (std::chrono::steady_clock::now () - t0).count ();
  }
  catch (const pcl_neural_sdf::ReconstructionError &)
  {
    throw;
  }
  catch (const std::exception &e)
  {
    throw pcl_neural_sdf::ReconstructionError (e.what ());
  }
}

template <typename PointInT> void
pcl::NeuralImplicitSurface<PointInT>::performReconstruction (PointCloud<PointInT> &points,
                                                             std::vector<Vertices> &polygons)
{
  PolygonMesh mesh;
  performReconstruction (mesh);
  PointCloud<PointXYZ> xyz;
  fromPCLPointCloud2 (mesh.cloud, xyz);
  points.clear ();
  points.resize (xyz.size ());
  for (std::size_t i = 0; i < xyz.size (); ++i)
  {
    points[i] = PointInT ();
    points[i].x = xyz[i].x;
    points[i].y = xyz[i].y;
    points[i].z = xyz[i].z;
  }
  points.width = static_cast<std::uint32_t> (points.size ());
  points.height = 1;
  points.is_dense = true;
  polygons = std::move (mesh.polygons);
}

#define PCL_INSTANTIATE_NeuralImplicitSurface(T) template class PCL_EXPORTS pcl::NeuralImplicitSurface<T>;
