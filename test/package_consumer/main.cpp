// Builds against an installed pcl_neural_sdf: find_package + the public header, without LibTorch headers.
#include <pcl_neural_sdf/surface/neural_implicit_surface.h>
#include <pcl/point_types.h>
#include <cstdio>
int main ()
{
  pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
  nis.setPreset ("neural_pull");
  std::printf ("%s iterations=%d scc=%d\n", nis.getClassName ().c_str (), nis.getIterations (), int (nis.getUseSignConsistency ()));
  return 0;
}
