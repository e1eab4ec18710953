#include <pcl_neural_sdf/meshing/iso_surface.h>

#include "mesh/marching_cubes.h"

#include <vtkFloatArray.h>
#include <vtkImageContinuousDilate3D.h>
#include <vtkImageContinuousErode3D.h>
#include <vtkImageData.h>
#include <vtkImageGaussianSmooth.h>
#include <vtkPointData.h>
#include <vtkSmartPointer.h>

#include <cmath>
#include <stdexcept>

namespace pcl_neural_sdf
{
void
OccupancyIsoSurface::reconstruct (const OccupancyVolume &v, pcl::PolygonMesh &mesh) const
{
  if (v.counts.empty ())
    throw std::invalid_argument ("the occupancy volume is empty");
  // Margin: room for the closing and the Gaussian tail, so the surface stays closed.
  const int margin = closing_radius_ + int (std::ceil (3 * sigma_)) + 2;
  const int d[3] = {v.dims.x () + 2 * margin, v.dims.y () + 2 * margin, v.dims.z () + 2 * margin};
  auto img = vtkSmartPointer<vtkImageData>::New ();
  img->SetDimensions (d[0], d[1], d[2]);
  img->AllocateScalars (VTK_FLOAT, 1);
  auto *p = static_cast<float *> (img->GetScalarPointer ());
  std::size_t occupied = 0;
  for (int k = 0; k < d[2]; ++k)
    for (int j = 0; j < d[1]; ++j)
      for (int i = 0; i < d[0]; ++i)
      {
        const bool on = v.count (i - margin, j - margin, k - margin) >= min_count_;
        occupied += on;
        p[std::size_t (i) + std::size_t (d[0]) * (j + std::size_t (d[1]) * k)] = on ? 1.f : 0.f;
      }
  if (occupied == 0)
    throw std::invalid_argument ("no voxel reaches the minimum count");

  vtkSmartPointer<vtkImageData> current = img;
  if (closing_radius_ > 0)
  {
    const int ks = 2 * closing_radius_ + 1;
    auto dil = vtkSmartPointer<vtkImageContinuousDilate3D>::New ();
    dil->SetInputData (current);
    dil->SetKernelSize (ks, ks, ks);
    auto ero = vtkSmartPointer<vtkImageContinuousErode3D>::New ();
    ero->SetInputConnection (dil->GetOutputPort ());
    ero->SetKernelSize (ks, ks, ks);
    ero->Update ();
    current = ero->GetOutput ();
  }
  if (sigma_ > 0)
  {
    auto g = vtkSmartPointer<vtkImageGaussianSmooth>::New ();
    g->SetInputData (current);
    g->SetDimensionality (3);
    g->SetStandardDeviations (sigma_, sigma_, sigma_);
    g->SetRadiusFactors (3, 3, 3);
    g->Update ();
    current = g->GetOutput ();
  }
  const auto *q = static_cast<const float *> (current->GetScalarPointer ());
  std::vector<float> values (q, q + std::size_t (d[0]) * d[1] * d[2]);
  // marchingCubes keeps the side above the iso-level inside only after the orientation check; values exactly at
  // the level would pinch the surface.
  for (auto &x : values)
    if (x == float (iso_))
      x = float (iso_) - 1e-6f;
  const Eigen::Vector3d origin = v.centre (-margin, -margin, -margin);
  marchingCubes (values, d, origin, v.spacing, iso_, 1.0, Eigen::Vector3d::Zero (), mesh);
}
} // namespace pcl_neural_sdf
