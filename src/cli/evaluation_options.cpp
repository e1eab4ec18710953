#include "cli/evaluation_options.h"
#include "cli/option_table.h"

namespace pcl_neural_sdf
{
namespace cli
{
namespace
{
const OptionTable<SurfaceDistanceOptions> &
distanceTable ()
{
  using O = SurfaceDistanceOptions;
  static const OptionTable<O> t = [] {
    OptionTable<O> t;
    t.number ("-samples", &O::samples, "points sampled uniformly by area on each mesh", 1, 1e8, "")
        .number ("-repeats", &O::repeats, "repeats of the paper's protocol (keep a random fraction of each side)", 1, 1000, "")
        .number ("-keep", &O::keep_fraction, "fraction kept per repeat", 0.01, 1, "")
        .number ("-seed", &O::seed, "random seed of the sampling", 0, 9e15, "");
    return t;
  }();
  return t;
}
} // namespace

std::vector<OptionDoc>
surfaceDistanceOptionDocs ()
{
  return distanceTable ().docs (SurfaceDistanceOptions ());
}

SurfaceDistanceOptions
parseSurfaceDistanceOptions (const CommandLine &args)
{
  SurfaceDistanceOptions o;
  distanceTable ().parse (args, o);
  return o;
}
} // namespace cli
} // namespace pcl_neural_sdf
