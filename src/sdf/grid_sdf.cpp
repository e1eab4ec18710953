#include "sdf/grid_sdf.h"

#include "mesh/large_buffer.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace pcl_neural_sdf
{
namespace detail
{
GridSdf::GridSdf (const std::array<int, 3> &dims, const Eigen::Vector3d &origin, double cell)
  : dims_ (dims), origin_ (origin), cell_ (cell)
{
  torch::Tensor grid = torch::empty ({dims[2], dims[1], dims[0]});
  adviseHugePages (grid.data_ptr (), std::size_t (grid.numel ()) * sizeof (float));
  grid_ = register_parameter ("grid", grid.zero_ ());
}

void
GridSdf::setValues (const std::vector<float> &values)
{
  if (values.size () != std::size_t (grid_.numel ()))
    throw std::logic_error ("GridSdf::setValues: wrong number of values");
  torch::NoGradGuard ng;
  grid_.copy_ (torch::from_blob (const_cast<float *> (values.data ()), grid_.sizes (), torch::kFloat32));
}

torch::Tensor
GridSdf::forward (const torch::Tensor &x)
{
  const auto opts = x.options ().requires_grad (false);
  const torch::Tensor origin = torch::tensor ({origin_[0], origin_[1], origin_[2]}, opts);
  const torch::Tensor last = torch::tensor ({double (dims_[0] - 1), double (dims_[1] - 1), double (dims_[2] - 1)}, opts);
  const torch::Tensor p = (x - origin) / cell_;
  const torch::Tensor pc = torch::minimum (torch::maximum (p, torch::zeros_like (last)), last);
  const torch::Tensor outside = ((p - pc) * cell_).norm (2, 1, true);
  const torch::Tensor corner = torch::minimum (pc.detach ().floor (), last - 1);
  const torch::Tensor u = pc - corner;
  const torch::Tensor ci = corner.to (torch::kLong);
  const torch::Tensor flat = grid_.reshape ({-1}).to (x.device ());
  const torch::Tensor base = (ci.select (1, 2) * dims_[1] + ci.select (1, 1)) * dims_[0] + ci.select (1, 0);
  const torch::Tensor ux = u.select (1, 0), uy = u.select (1, 1), uz = u.select (1, 2);
  torch::Tensor s = torch::zeros_like (ux);
  for (int c = 0; c < 8; ++c)
  {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = c >> 2;
    const torch::Tensor w = (dx ? ux : 1 - ux) * (dy ? uy : 1 - uy) * (dz ? uz : 1 - uz);
    s = s + w * flat.index_select (0, base + ((dz * dims_[1] + dy) * dims_[0] + dx));
  }
  return s.unsqueeze (1) + outside;
}

std::map<std::string, std::string>
GridSdf::architecture () const
{
  auto text = [] (double v) {
    char buf[40];
    std::snprintf (buf, sizeof buf, "%.17g", v);
    return std::string (buf);
  };
  return {{"type", "grid"},
          {"grid_nx", std::to_string (dims_[0])},
          {"grid_ny", std::to_string (dims_[1])},
          {"grid_nz", std::to_string (dims_[2])},
          {"grid_origin_x", text (origin_[0])},
          {"grid_origin_y", text (origin_[1])},
          {"grid_origin_z", text (origin_[2])},
          {"grid_cell", text (cell_)}};
}

std::shared_ptr<SdfModel>
makeGridSdf (const std::map<std::string, std::string> &a)
{
  auto number = [&] (const std::string &k) {
    const auto it = a.find (k);
    if (it == a.end ())
      throw std::runtime_error ("field architecture lacks '" + k + "'");
    char *end = nullptr;
    const double x = std::strtod (it->second.c_str (), &end);
    if (it->second.empty () || *end != '\0' || !std::isfinite (x))
      throw std::runtime_error ("field architecture: " + k + " '" + it->second + "' is not a finite number");
    return x;
  };
  std::array<int, 3> dims{};
  double nodes = 1;
  for (int i = 0; i < 3; ++i)
  {
    const std::string k = std::string ("grid_n") + "xyz"[i];
    const double v = number (k);
    if (v != std::floor (v) || v < 2 || v > 65536)
      throw std::runtime_error ("field architecture: " + k + " is not a whole number in [2, 65536]");
    dims[i] = int (v);
    nodes *= v;
  }
  if (nodes > double (1 << 28))
    throw std::runtime_error ("field architecture: a grid of more than 2^28 nodes");
  const double cell = number ("grid_cell");
  if (!(cell > 0))
    throw std::runtime_error ("field architecture: grid_cell must be > 0");
  return std::make_shared<GridSdf> (dims, Eigen::Vector3d (number ("grid_origin_x"), number ("grid_origin_y"),
                                                           number ("grid_origin_z")),
                                    cell);
}

} // namespace detail
} // namespace pcl_neural_sdf
