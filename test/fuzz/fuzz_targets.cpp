// Every reader of a file a user hands the tools: tracked sequences, PLUS XML, calibration inputs, meshes, clouds and
// learned fields. Each target writes the bytes to a scratch file of the reader's extension and calls the library.
#include "fuzz_target.h"

#include <pcl_neural_sdf/calibration/nwire_calibration.h>
#include <pcl_neural_sdf/calibration/target_calibration.h>
#include <pcl_neural_sdf/io/tracked_sequence.h>
#include <pcl_neural_sdf/io/plus_config.h>
#include <pcl_neural_sdf/io/cloud_io.h>
#include <pcl_neural_sdf/io/mesh_io.h>
#include <pcl_neural_sdf/sdf/sdf_field.h>

#include <cstdio>
#include <stdexcept>

namespace
{
using namespace pcl_neural_sdf;
using pns_fuzz::expectCleanError;
using pns_fuzz::scratchFile;

/** fCal's phantom (three N-wire patterns, PLUS's fCal 2.0 geometry) for the results-file target. */
const char *const kNWireConfig = R"(<PlusConfiguration version="2.1">
  <CoordinateDefinitions>
    <Transform From="Phantom" To="Reference" Matrix="1 0 0 15 0 1 0 -25 0 0 1 40 0 0 0 1"/>
  </CoordinateDefinitions>
  <PhantomDefinition><Geometry>
    <Pattern Type="NWire">
      <Wire Name="7:G1_g1" EndPointFront="30.0 0.0 20.0" EndPointBack="30.0 40.0 20.0" />
      <Wire Name="8:L1_h1" EndPointFront="55.0 0.0 20.0" EndPointBack="35.0 40.0 20.0" />
      <Wire Name="9:M1_m1" EndPointFront="60.0 0.0 20.0" EndPointBack="60.0 40.0 20.0" />
    </Pattern>
    <Pattern Type="NWire">
      <Wire Name="4:G3_g3" EndPointFront="30.0 0.0 10.0" EndPointBack="30.0 40.0 10.0" />
      <Wire Name="5:H3_l3" EndPointFront="35.0 0.0 10.0" EndPointBack="55.0 40.0 10.0" />
      <Wire Name="6:M3_m3" EndPointFront="60.0 0.0 10.0" EndPointBack="60.0 40.0 10.0" />
    </Pattern>
  </Geometry></PhantomDefinition>
</PlusConfiguration>
)";

std::string
nwireConfigFile ()
{
  static const std::string path = [] {
    const std::string text = kNWireConfig;
    return scratchFile (reinterpret_cast<const std::uint8_t *> (text.data ()), text.size (), ".config.xml");
  }();
  return path;
}

/** A mesh as every tool reads it (loadMesh: the checks, then VTK's reader or ours). The simulator's mesh phantom reads
  * through the same checked reader (detail::readPolyDataFile) and is left out: building its distance structure makes
  * an execution ~100x slower. */
int
readMesh (const std::uint8_t *data, std::size_t size, const std::string &extension)
{
  return expectCleanError ([&] { loadMesh (scratchFile (data, size, extension)); });
}
} // namespace

PNS_FUZZ_TARGET (mha)
{
  return expectCleanError ([&] { readTrackedSequence (scratchFile (data, size, ".mha")); });
}

PNS_FUZZ_TARGET (nrrd)
{
  return expectCleanError ([&] { readTrackedSequence (scratchFile (data, size, ".nrrd")); });
}

/** A PLUS device-set config: its Image→Probe transform (as -config reads it), and the phantom definition. */
PNS_FUZZ_TARGET (plus_config)
{
  const std::string path = scratchFile (data, size, ".xml");
  expectCleanError ([&] { readConfigTransform (path, "Image", "Probe"); });
  return expectCleanError ([&] { readFcalNWireData (path, path); });
}

/** fCal's results (segmented wire points and poses per frame), with a fixed phantom config. */
PNS_FUZZ_TARGET (fcal_results)
{
  const std::string config = nwireConfigFile ();
  return expectCleanError ([&] { readFcalNWireData (scratchFile (data, size, ".results.xml"), config); });
}

/** Segmented points with their poses (pcl_us_calibrate -mode point / plane). */
PNS_FUZZ_TARGET (point_csv)
{
  return expectCleanError ([&] { readTrackedImagePointsCsv (scratchFile (data, size, ".csv")); });
}

PNS_FUZZ_TARGET (mesh_ply) { return readMesh (data, size, ".ply"); }
PNS_FUZZ_TARGET (mesh_stl) { return readMesh (data, size, ".stl"); }
PNS_FUZZ_TARGET (mesh_obj) { return readMesh (data, size, ".obj"); }
PNS_FUZZ_TARGET (mesh_vtk) { return readMesh (data, size, ".vtk"); }

PNS_FUZZ_TARGET (cloud_pcd)
{
  return expectCleanError ([&] { loadPointCloud (scratchFile (data, size, ".pcd")); });
}

/** A PLY point cloud goes through PCL's PLY reader, not VTK's. */
PNS_FUZZ_TARGET (cloud_ply)
{
  return expectCleanError ([&] { loadPointCloud (scratchFile (data, size, ".ply")); });
}

PNS_FUZZ_TARGET (cloud_xyz)
{
  return expectCleanError ([&] { loadPointCloud (scratchFile (data, size, ".xyz")); });
}

/** The same files read with their normals (pcl_neural_surface): PCD normal_x/y/z, PLY nx/ny/nz, six-column .xyz. */
PNS_FUZZ_TARGET (cloud_normals_pcd)
{
  bool has_normals = false;
  return expectCleanError ([&] { loadPointCloudWithNormals (scratchFile (data, size, ".pcd"), has_normals); });
}

PNS_FUZZ_TARGET (cloud_normals_ply)
{
  bool has_normals = false;
  return expectCleanError ([&] { loadPointCloudWithNormals (scratchFile (data, size, ".ply"), has_normals); });
}

PNS_FUZZ_TARGET (cloud_normals_xyz)
{
  bool has_normals = false;
  return expectCleanError ([&] { loadPointCloudWithNormals (scratchFile (data, size, ".xyz"), has_normals); });
}

/** A learned field (pcl_neural_surface -save_field), then one evaluation of it. */
PNS_FUZZ_TARGET (nsdf)
{
  return expectCleanError ([&] {
    const SdfField field = SdfField::load (scratchFile (data, size, ".nsdf"));
    float xyz[3] = {0, 0, 0}, sdf = 0;
    field.evaluateNormalised (xyz, 1, &sdf);
  });
}
