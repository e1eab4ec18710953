// Internal: pcl::PolygonMesh → vtkPolyData (points in double), shared by the distance, VTP and rendering code.
#pragma once

#include <pcl/PolygonMesh.h>

#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

namespace pcl_neural_sdf
{
namespace detail
{
vtkSmartPointer<vtkPolyData> toVtkPolyData (const pcl::PolygonMesh &mesh);
} // namespace detail
} // namespace pcl_neural_sdf
