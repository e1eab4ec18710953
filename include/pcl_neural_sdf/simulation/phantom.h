#pragma once

#include <pcl/PolygonMesh.h>

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace pcl_neural_sdf
{
/** A solid object with a signed distance (mm, negative inside) for the sweep simulator and as ground truth. */
class Phantom
{
public:
  virtual ~Phantom () = default;
  /** Signed distance at a point of the phantom's frame: exact, or a conservative bound (the ellipsoid's is Quilez's
    * approximation, right in sign only). */
  virtual double sdf (const Eigen::Vector3d &p) const = 0;
  /** How far sdf () may be from a 1-Lipschitz function of the same sign (|f (p) − f (q)| ≤ |p − q|), mm: 0 for an
    * exact distance or a bound built from exact ones by min, max, smooth unions and shears divided by their stretch;
    * a mesh phantom's interpolated far field, √3 of its lattice step; infinity where nothing is known (the ellipsoid's
    * approximation). The simulator decides a block of pixels farther from the surface than its radius plus twice
    * this from one value. */
  virtual double sdfTolerance () const { return 0.0; }
  /** sdf (p), and in `tolerance` how far that value may be from the 1-Lipschitz function at p: at most
    * sdfTolerance (), 0 where it is exact (a mesh phantom near its surface). The simulator's blocks near the surface
    * are decided on the exact values. */
  virtual double sdfWithTolerance (const Eigen::Vector3d &p, double &tolerance) const
  {
    tolerance = sdfTolerance ();
    return sdf (p);
  }
  virtual Eigen::Vector3d boxMin () const = 0;
  virtual Eigen::Vector3d boxMax () const = 0;
  virtual std::string name () const = 0;
  /** The topology the phantom has by construction (components, genus), for tests and reports. */
  virtual int expectedGenus () const { return 0; }

  /** The surface as a mesh in the phantom's frame: marching cubes of the SDF at `voxel` mm for the analytic
    * phantoms; a mesh phantom's own triangles (`voxel` unused). */
  virtual pcl::PolygonMesh groundTruthMesh (double voxel = 0.25) const;

  /** Built-ins: sphere, ellipsoid, torus, vertebra, carotid, hip, atlas (genus 3, 3 mm arches), atlas_thin (the same with 1.6–2 mm arches), sacrum (127 mm,
    * genus 8), scapula (133 mm, a 2 mm blade), bracket (a 40 mm L-shaped CAD part, sharp edges, two holes: genus 2),
    * plate (50 x 35 x 1.5 mm, sharp edges). Throws std::invalid_argument on another name. */
  static std::shared_ptr<Phantom> builtIn (const std::string &name);
  static std::vector<std::string> builtInNames ();
  /** A closed triangle mesh file (.stl, .ply, .obj, .vtk) as a phantom, exactly: distance to the nearest triangle,
    * sign by the angle-weighted pseudo-normal of its nearest face, edge or vertex (right for thin plates, sharp edges
    * and tips of a closed, consistently oriented mesh); its truth mesh is the file's triangles (turned outward when
    * the file's are inside out); its genus is the mesh's. On load the sign is checked against the generalised
    * winding number near the mesh's sharpest features. Throws std::runtime_error naming the file when it cannot be
    * read, is empty, open, non-manifold, inconsistently oriented, has a zero-area triangle, or fails that check. */
  static std::shared_ptr<Phantom> fromMeshFile (const std::string &path);
  /** The phantom scaled by `factor` about its frame's origin: distance factor·sdf (p / factor), box and tolerance
    * scaled, the same genus (how cost grows with an object's size). Throws std::invalid_argument unless
    * 0 < factor < infinity. */
  static std::shared_ptr<Phantom> scaled (std::shared_ptr<const Phantom> phantom, double factor);
};
} // namespace pcl_neural_sdf
