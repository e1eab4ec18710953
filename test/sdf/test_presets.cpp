// The learner's settings: one struct per concern, each checking its own values, and the one registry of presets
// that says what "auto" runs and falls back to.
#include <pcl_neural_sdf/sdf/sdf_options.h>
#include <pcl_neural_sdf/sdf/sdf_presets.h>
#include <pcl_neural_sdf/surface/neural_implicit_surface.h>
#include <pcl_neural_sdf/reconstruction/freehand_reconstruction.h>

#include <gtest/gtest.h>

#include <pcl/point_types.h>

#include <set>
#include <stdexcept>
#include <string>

using namespace pcl_neural_sdf;

namespace
{
std::string
validationError (const SdfOptions &o)
{
  try
  {
    o.validate ();
  }
  catch (const std::invalid_argument &e)
  {
    return e.what ();
  }
  return "";
}
} // namespace

TEST (Presets, TheDefaultIsOneAndTheSameEverywhere)
{
  // SdfOptions{}, the class, the freehand path and the trainer all start from what auto runs on a CPU: the grid.
  const SdfOptions grid = SdfPresets::get ("grid");
  EXPECT_EQ (SdfPresets::resolve ("auto"), "grid");
  EXPECT_EQ (SdfOptions ().field, FieldType::Grid);
  EXPECT_EQ (SdfOptions ().schedule.iterations, grid.schedule.iterations);
  EXPECT_EQ (SdfOptions ().grid.close, grid.grid.close);
  EXPECT_EQ (SdfOptions ().meshing.resolution, grid.meshing.resolution);
  pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
  EXPECT_EQ (nis.getOptions ().field, FieldType::Grid);
  EXPECT_EQ (nis.getOptions ().schedule.iterations, grid.schedule.iterations);
  const FreehandReconstructionOptions f;
  EXPECT_EQ (f.learner.field, FieldType::Grid);
  ASSERT_TRUE (f.learner_fallback.has_value ());
  EXPECT_EQ (f.learner_fallback->network.hidden_width, SdfPresets::get ("small_network").network.hidden_width);
  EXPECT_NO_THROW (SdfOptions ().validate ());
}

TEST (Presets, EveryPresetIsListedOnceWithALineAndValidates)
{
  std::set<std::string> seen;
  for (const auto &e : SdfPresets::entries ())
  {
    EXPECT_TRUE (seen.insert (e.name).second) << e.name;
    EXPECT_FALSE (e.summary.empty ()) << e.name;
    EXPECT_EQ (e.summary.find ('\n'), std::string::npos) << e.name;
    EXPECT_NO_THROW (SdfPresets::get (e.name).validate ()) << e.name;
  }
  EXPECT_EQ (SdfPresets::names ().front (), "auto");
  for (const char *n : {"grid", "small_network", "funsr", "paper", "neural_pull", "scc_only", "adl_only"})
    EXPECT_TRUE (seen.count (n)) << n;
}

TEST (Presets, AutoResolvesByDeviceAndOnlyAutoOnACpuFallsBack)
{
  EXPECT_EQ (SdfPresets::resolve ("auto", "cpu"), "grid");
  EXPECT_EQ (SdfPresets::resolve ("auto", "cuda"), "funsr");
  EXPECT_EQ (SdfPresets::resolve ("auto", "cuda:1"), "funsr");
  EXPECT_EQ (SdfPresets::resolve ("paper", "cuda"), "paper");
  EXPECT_EQ (SdfPresets::get ("auto", "cuda").field, FieldType::Mlp);
  EXPECT_EQ (SdfPresets::get ("auto", "cuda").device, "cuda");
  EXPECT_EQ (SdfPresets::fallback ("auto", "cpu"), "small_network");
  EXPECT_EQ (SdfPresets::fallback ("auto", "cuda"), "");
  EXPECT_EQ (SdfPresets::fallback ("grid", "cpu"), "");
  EXPECT_FALSE (SdfPresets::fallbackOptions ("funsr").has_value ());
  ASSERT_TRUE (SdfPresets::fallbackOptions ("auto").has_value ());
  EXPECT_EQ (SdfPresets::fallbackOptions ("auto")->field, FieldType::Mlp);
}

TEST (Presets, AnUnknownNameIsRefusedListingTheKnownOnes)
{
  for (auto call : {+[] { SdfPresets::get ("fats"); }, +[] { SdfPresets::fallback ("fats"); },
                    +[] { FreehandReconstructionOptions::preset ("fats"); }})
  {
    try
    {
      call ();
      ADD_FAILURE () << "no error";
    }
    catch (const std::invalid_argument &e)
    {
      const std::string m = e.what ();
      EXPECT_NE (m.find ("unknown preset 'fats'"), std::string::npos) << m;
      EXPECT_NE (m.find ("small_network"), std::string::npos) << m;
    }
  }
}

TEST (Presets, TheReferencePresetsDifferOnlyWhereTheyAreDocumentedTo)
{
  const SdfOptions funsr = SdfPresets::get ("funsr");
  EXPECT_EQ (funsr.field, FieldType::Mlp);
  EXPECT_TRUE (funsr.losses.use_scc && funsr.losses.use_adl);
  EXPECT_EQ (funsr.network.hidden_layers, 8);
  EXPECT_EQ (funsr.network.hidden_width, 256);
  EXPECT_EQ (funsr.schedule.iterations, 15000);
  EXPECT_EQ (funsr.sampling.knn_k, 50);
  const SdfOptions np = SdfPresets::get ("neural_pull"), scc = SdfPresets::get ("scc_only"), adl = SdfPresets::get ("adl_only");
  EXPECT_FALSE (np.losses.use_scc || np.losses.use_adl);
  EXPECT_TRUE (scc.losses.use_scc && !scc.losses.use_adl);
  EXPECT_TRUE (!adl.losses.use_scc && adl.losses.use_adl);
  EXPECT_EQ (np.schedule.iterations, funsr.schedule.iterations);
  const SdfOptions paper = SdfPresets::get ("paper");
  EXPECT_TRUE (paper.losses.squared_pull && paper.losses.half_adversarial);
  EXPECT_EQ (paper.schedule.iterations, 20000);
  const SdfOptions small = SdfPresets::get ("small_network");
  EXPECT_EQ (small.network.hidden_layers, 4);
  EXPECT_FALSE (small.losses.use_adl);
  EXPECT_EQ (small.schedule.iterations, 800);
}

TEST (Options, EachConcernNamesTheSettingOutOfRange)
{
  SdfOptions o;
  o.schedule.iterations = -1;
  EXPECT_NE (validationError (o).find ("iterations"), std::string::npos);
  EXPECT_THROW (o.schedule.validate (), std::invalid_argument);
  o = SdfOptions ();
  o.grid.close = 60;
  EXPECT_NE (validationError (o).find ("grid_close"), std::string::npos);
  EXPECT_THROW (o.grid.validate (), std::invalid_argument);
  o = SdfOptions ();
  o.meshing.resolution = 4;
  EXPECT_NE (validationError (o).find ("resolution"), std::string::npos);
  o = SdfOptions ();
  o.sampling.knn_k = 0;
  EXPECT_NE (validationError (o).find ("knn_k"), std::string::npos);
  o = SdfPresets::get ("funsr");
  o.network.skip_layer = 9;
  EXPECT_NE (validationError (o).find ("skip_layer"), std::string::npos);
  o = SdfPresets::get ("funsr");
  o.discriminator.learning_rate = 0;
  EXPECT_NE (validationError (o).find ("learning rate"), std::string::npos);
  o = SdfPresets::get ("funsr");
  o.losses.lambda_scc = -1;
  EXPECT_NE (validationError (o).find ("loss weights"), std::string::npos);
  // The rules between concerns: the grid has no adversarial constraint and finds its own targets.
  o = SdfOptions ();
  o.losses.use_adl = true;
  EXPECT_NE (validationError (o).find ("adversarial"), std::string::npos);
  o.losses.use_adl = false;
  o.sampling.boundary_only = true;
  EXPECT_NE (validationError (o).find ("boundary"), std::string::npos);
  o.field = FieldType::Mlp;
  EXPECT_EQ (validationError (o), "");
}

TEST (Options, TheClassSetsAConcernWholeAndKeepsItsDeviceThroughAPreset)
{
  pcl::NeuralImplicitSurface<pcl::PointXYZ> nis;
  GridOptions g = nis.getGridOptions ();
  g.close = 3;
  nis.setGridOptions (g);
  EXPECT_EQ (nis.getOptions ().grid.close, 3);
  nis.setFieldType (FieldType::Mlp);
  EXPECT_EQ (nis.getFieldType (), FieldType::Mlp);
  nis.setDevice ("cuda");
  nis.setPreset ("auto");  // resolved for the device set: the reference, with no fallback
  EXPECT_EQ (nis.getOptions ().field, FieldType::Mlp);
  EXPECT_EQ (nis.getDevice (), "cuda");
  EXPECT_FALSE (nis.hasFallbackOptions ());
  nis.setDevice ("cpu");
  nis.setPreset ("auto");
  EXPECT_EQ (nis.getOptions ().field, FieldType::Grid);
  EXPECT_TRUE (nis.hasFallbackOptions ());
}
