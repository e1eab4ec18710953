#include <pcl_neural_sdf/evaluation/curvature_report.h>
#include <pcl_neural_sdf/evaluation/mesh_topology.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace pcl_neural_sdf
{
void
checkBallRadii (const std::vector<double> &radii)
{
  if (radii.empty ())
    throw std::invalid_argument ("no ball radii given");
  for (double x : radii)
    if (!(x > 0) || !(x <= 0.5))
    {
      std::ostringstream m;
      m << "ball radii must be in (0, 0.5] (the mesh scaled to unit size), not " << x;
      throw std::invalid_argument (m.str ());
    }
}

CurvatureReport
curvatureReport (const pcl::PolygonMesh &mesh, const std::vector<double> &radii)
{
  checkBallRadii (radii);
  CurvatureReport r;
  r.vertex = computeGaussianCurvature (mesh);
  const std::vector<Eigen::VectorXd> balls = ballCurvature (mesh, radii);
  r.euler_characteristic = computeMeshTopology (mesh).euler_characteristic;
  r.labels.push_back ("vertex");
  r.summaries.push_back (summarise (r.vertex.curvature));
  for (std::size_t i = 0; i < radii.size (); ++i)
  {
    std::ostringstream l;
    l << radii[i];
    r.labels.push_back (l.str ());
    r.summaries.push_back (summarise (balls[i]));
  }
  return r;
}

std::string
curvatureSummaryCsv (const CurvatureReport &r)
{
  std::ostringstream t;
  t << "radius,mean,median,q1,q3,iqr\n";
  for (std::size_t i = 0; i < r.labels.size (); ++i)
  {
    const DistributionSummary &s = r.summaries[i];
    t << r.labels[i] << "," << s.mean << "," << s.median << "," << s.q1 << "," << s.q3 << "," << s.iqr << "\n";
  }
  return t.str ();
}

std::string
curvatureDensityCsv (const CurvatureReport &r)
{
  std::ostringstream t;
  t << "radius,x,density\n";
  for (std::size_t i = 0; i < r.labels.size (); ++i)
    for (std::size_t k = 0; k < r.summaries[i].kde_x.size (); ++k)
      t << r.labels[i] << "," << r.summaries[i].kde_x[k] << "," << r.summaries[i].kde_density[k] << "\n";
  return t.str ();
}

std::string
vertexCurvatureCsv (const CurvatureReport &r)
{
  const GaussianCurvature &g = r.vertex;
  std::ostringstream o;
  o << "x,y,z,angle_deficit,mixed_area,K\n";
  for (std::size_t i = 0; i < g.vertices.size (); ++i)
    o << g.vertices[i].x << "," << g.vertices[i].y << "," << g.vertices[i].z << "," << g.angle_deficit[i] << ","
      << g.mixed_area[i] << "," << g.curvature[i] << "\n";
  return o.str ();
}

Json
curvatureSummaryJson (const CurvatureReport &r)
{
  Json summary;
  for (std::size_t i = 0; i < r.labels.size (); ++i)
  {
    const DistributionSummary &s = r.summaries[i];
    Json j;
    j.set ("mean", s.mean).set ("median", s.median).set ("q1", s.q1).set ("q3", s.q3).set ("iqr", s.iqr);
    summary.set (r.labels[i], j);
  }
  return summary;
}

CurvatureDensities
readCurvatureDensityCsv (const std::string &path)
{
  std::ifstream f (path);
  if (!f)
    throw std::runtime_error (path + ": cannot open for reading");
  std::string line;
  std::getline (f, line);
  if (line != "radius,x,density")
    throw std::runtime_error (path + ": not a pcl_mesh_curvature -kde CSV (header 'radius,x,density')");
  CurvatureDensities d;
  std::map<std::string, std::size_t> index;
  for (int lineno = 2; std::getline (f, line); ++lineno)
  {
    const auto a = line.find (','), b = a == std::string::npos ? a : line.find (',', a + 1);
    double xd[2];
    bool ok = b != std::string::npos && line.find (',', b + 1) == std::string::npos;
    for (int k = 0; ok && k < 2; ++k)
    {
      const std::string field = k == 0 ? line.substr (a + 1, b - a - 1) : line.substr (b + 1);
      char *end = nullptr;
      xd[k] = std::strtod (field.c_str (), &end);
      ok = !field.empty () && end && *end == '\0' && std::isfinite (xd[k]);
    }
    if (!ok)
      throw std::runtime_error (path + ": line " + std::to_string (lineno) + " is not 'radius,x,density'");
    const std::string label = line.substr (0, a);
    auto it = index.find (label);
    if (it == index.end ())
    {
      it = index.emplace (label, d.labels.size ()).first;
      d.labels.push_back (label);
      d.x.emplace_back ();
      d.density.emplace_back ();
    }
    d.x[it->second].push_back (xd[0]);
    d.density[it->second].push_back (xd[1]);
  }
  return d;
}
} // namespace pcl_neural_sdf
