#include "sdf/sdf_field_impl.h"
#include "sdf/losses.h"
#include <pcl_neural_sdf/io/atomic_file.h>
#include <pcl_neural_sdf/io/file_read.h>
#include "io/printable.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace pcl_neural_sdf
{
namespace
{
constexpr std::int64_t kChunk = 1 << 16;  // points per forward pass when evaluating

void
requireField (const void *impl)
{
  if (!impl)
    throw std::logic_error ("SdfField is empty: train or load a field first");
}
using FieldHeader = std::map<std::string, std::string>;

/** The magic line, then "key value" lines up to end_header: printable, at most 256 bytes each. */
FieldHeader
readFieldHeader (std::ifstream &f, const std::string &path)
{
  std::string line;
  if (!std::getline (f, line) || line != "PCL_NEURAL_SDF_FIELD 1")
    throw std::runtime_error (path + ": not a pcl_neural_sdf field file (bad magic line)");
  FieldHeader header;
  while (std::getline (f, line) && line != "end_header")
  {
    for (char c : line)
      if ((static_cast<unsigned char> (c) < 0x20 && c != '\t' && c != '\r') || static_cast<unsigned char> (c) > 0x7e ||
          line.size () > 256)
        throw std::runtime_error (path + ": the header holds a binary byte or an overlong line (not a field file?)");
    std::istringstream ls (line);
    std::string k, v;
    ls >> k >> v;
    header[k] = v;
  }
  if (line != "end_header")
    throw std::runtime_error (path + ": truncated header");
  return header;
}

/** The architecture the header claims must fit in the bytes that follow (float32 values; a network's
  * hidden-to-hidden matrices alone are (layers - 1) · width²) before anything is allocated for it. */
void
checkHeaderFitsFile (std::ifstream &f, FieldHeader &header, const std::string &path)
{
  const std::streamoff here = f.tellg ();
  f.seekg (0, std::ios::end);
  const double remaining = double (f.tellg () - here);
  f.seekg (here);
  auto count = [&] (const char *k) {
    const auto it = header.find (k);
    return it == header.end () ? 0.0 : std::strtod (it->second.c_str (), nullptr);
  };
  const double layers = count ("hidden_layers"), width = count ("hidden_width");
  const double grid_nodes = count ("grid_nx") * count ("grid_ny") * count ("grid_nz");
  if (std::isfinite (grid_nodes) && 4.0 * grid_nodes > remaining)
    throw std::runtime_error (path + ": truncated: the header's grid (" + printable (header["grid_nx"]) + " x " +
                              printable (header["grid_ny"]) + " x " + printable (header["grid_nz"]) +
                              ") needs more bytes than the file holds");
  if (std::isfinite (layers * width) && 4.0 * (std::max (0.0, layers - 1) * width * width + 4 * width) > remaining)
    throw std::runtime_error (path + ": truncated: the header's network (" + printable (header["hidden_layers"]) + " x " +
                              printable (header["hidden_width"]) + ") needs more bytes than the file holds");
}

/** A header value as a finite number; std::out_of_range when the key is missing. */
double
headerNumber (const FieldHeader &header, const std::string &k)
{
  const std::string &v = header.at (k);
  char *end = nullptr;
  const double x = std::strtod (v.c_str (), &end);
  if (v.empty () || *end != '\0' || !std::isfinite (x))
    throw std::runtime_error ("header " + k + " '" + printable (v) + "' is not a finite number");
  return x;
}

UnitBoxNormalisation
headerNormalisation (const FieldHeader &header)
{
  UnitBoxNormalisation norm;
  norm.centre = Eigen::Vector3d (headerNumber (header, "centre_x"), headerNumber (header, "centre_y"),
                                 headerNumber (header, "centre_z"));
  norm.scale = headerNumber (header, "scale");
  for (int a = 0; a < 3; ++a)
  {
    norm.box_min[a] = headerNumber (header, std::string ("box_min_") + "xyz"[a]);
    norm.box_max[a] = headerNumber (header, std::string ("box_max_") + "xyz"[a]);
  }
  return norm;
}

/** num_tensors tensors, each a "name ndims d0 d1 …" line and its float32 values, into the model's parameters of that
  * name, rank and shape; finite values only. */
void
readTensors (std::ifstream &f, FieldHeader &header, detail::SdfModel &model, const std::string &path)
{
  auto params = model.named_parameters ();
  const std::string count_text = header.count ("num_tensors") ? header["num_tensors"] : "0";
  char *count_end = nullptr;
  const std::size_t count = std::strtoul (count_text.c_str (), &count_end, 10);
  if (*count_end != '\0' || count_text[0] == '-')
    throw std::runtime_error (path + ": header num_tensors '" + printable (count_text) + "' is not a count");
  if (count != params.size ())
    throw std::runtime_error (path + ": tensor count " + std::to_string (count) + " does not match the architecture (" +
                              std::to_string (params.size ()) + ")");
  torch::NoGradGuard ng;
  std::string line;
  for (std::size_t i = 0; i < count; ++i)
  {
    if (!std::getline (f, line))
      throw std::runtime_error (path + ": truncated (tensor " + std::to_string (i) + " missing)");
    std::istringstream ls (line);
    std::string name;
    int ndim = 0;
    ls >> name >> ndim;
    torch::Tensor *target = params.find (name);
    // The rank before anything is sized by it (a garbled rank of 2^31 asked for 16 GB).
    if (!target || !ls || ndim != target->dim ())
      throw std::runtime_error (path + ": tensor " + std::to_string (i) + " unknown or of the wrong rank");
    std::vector<int64_t> dims (std::size_t (target->dim ()));
    for (auto &d : dims)
      ls >> d;
    if (!ls || target->sizes () != torch::IntArrayRef (dims))
      throw std::runtime_error (path + ": tensor " + std::to_string (i) + " of the wrong shape");
    torch::Tensor t = torch::empty (dims, torch::kFloat32);
    f.read (reinterpret_cast<char *> (t.data_ptr<float> ()), t.numel () * sizeof (float));
    if (!f)
      throw std::runtime_error (path + ": truncated data of tensor '" + name + "'");
    if (!torch::isfinite (t).all ().item<bool> ())
      throw std::runtime_error (path + ": tensor '" + name + "' holds non-finite values");
    target->copy_ (t);
  }
}
} // namespace

SdfField::SdfField () = default;
SdfField::SdfField (std::shared_ptr<Impl> impl) : impl_ (std::move (impl)) {}
SdfField::~SdfField () = default;

const UnitBoxNormalisation &
SdfField::normalisation () const
{
  requireField (impl_.get ());
  return impl_->norm;
}

std::map<std::string, std::string>
SdfField::architecture () const
{
  requireField (impl_.get ());
  return impl_->model->architecture ();
}

std::string
SdfField::device () const
{
  requireField (impl_.get ());
  return impl_->device.str ();
}

double
SdfField::pointSpacing () const
{
  requireField (impl_.get ());
  return impl_->point_spacing;
}

void
SdfField::evaluateNormalised (const float *xyz, std::size_t n, float *sdf) const
{
  requireField (impl_.get ());
  torch::NoGradGuard ng;
  impl_->model->eval ();
  for (std::size_t start = 0; start < n; start += kChunk)
  {
    const std::int64_t m = std::min<std::int64_t> (kChunk, n - start);
    torch::Tensor x = torch::from_blob (const_cast<float *> (xyz + 3 * start), {m, 3}, torch::kFloat32).to (impl_->device);
    torch::Tensor s = impl_->model->forward (x).reshape ({m}).to (torch::kCPU).contiguous ();
    std::copy (s.data_ptr<float> (), s.data_ptr<float> () + m, sdf + start);
  }
}

Eigen::VectorXf
SdfField::evaluate (const PointMatrix &points) const
{
  requireField (impl_.get ());
  const PointMatrix pn = impl_->norm.toNormalised (points);
  Eigen::VectorXf out (points.rows ());
  evaluateNormalised (pn.data (), pn.rows (), out.data ());
  return out * static_cast<float> (impl_->norm.scale);
}

void
SdfField::evaluateWithGradient (const PointMatrix &points, Eigen::VectorXf &sdf, PointMatrix &gradient) const
{
  requireField (impl_.get ());
  const PointMatrix pn = impl_->norm.toNormalised (points);
  const std::int64_t n = pn.rows ();
  sdf.resize (n);
  gradient.resize (n, 3);
  for (std::int64_t start = 0; start < n; start += kChunk)
  {
    const std::int64_t m = std::min<std::int64_t> (kChunk, n - start);
    torch::Tensor x = torch::from_blob (const_cast<float *> (pn.data () + 3 * start), {m, 3}, torch::kFloat32)
                          .to (impl_->device)
                          .clone ()
                          .requires_grad_ (true);
    torch::Tensor s = impl_->model->forward (x);
    torch::Tensor g = detail::sdfGradient (s, x, false).to (torch::kCPU).contiguous ();
    torch::Tensor sc = s.detach ().reshape ({m}).to (torch::kCPU).contiguous ();
    std::copy (sc.data_ptr<float> (), sc.data_ptr<float> () + m, sdf.data () + start);
    std::copy (g.data_ptr<float> (), g.data_ptr<float> () + 3 * m, gradient.data () + 3 * start);
  }
  // d(sdf·scale)/d(x_input) = scale · ∂s/∂x_n · 1/scale: the gradient is unchanged.
  sdf *= static_cast<float> (impl_->norm.scale);
}

void
SdfField::save (const std::string &path) const
{
  requireField (impl_.get ());
  writeAtomically (path, [&] (const std::string &tmp) {
    std::ofstream f (tmp, std::ios::binary);
    f << "PCL_NEURAL_SDF_FIELD 1\n";
    for (const auto &kv : impl_->model->architecture ())
      f << kv.first << ' ' << kv.second << '\n';
    f.precision (17);
    f << "centre_x " << impl_->norm.centre.x () << "\ncentre_y " << impl_->norm.centre.y () << "\ncentre_z "
      << impl_->norm.centre.z () << "\nscale " << impl_->norm.scale << '\n';
    for (int a = 0; a < 3; ++a)
      f << "box_min_" << "xyz"[a] << ' ' << impl_->norm.box_min[a] << "\nbox_max_" << "xyz"[a] << ' '
        << impl_->norm.box_max[a] << '\n';
    if (impl_->point_spacing > 0)
      f << "point_spacing " << impl_->point_spacing << '\n';
    const auto params = impl_->model->named_parameters ();
    f << "num_tensors " << params.size () << "\nend_header\n";
    for (const auto &p : params)
    {
      torch::Tensor t = p.value ().detach ().to (torch::kCPU).to (torch::kFloat32).contiguous ();
      f << p.key () << ' ' << t.dim ();
      for (auto d : t.sizes ())
        f << ' ' << d;
      f << '\n';
      f.write (reinterpret_cast<const char *> (t.data_ptr<float> ()), t.numel () * sizeof (float));
    }
    return bool (f.flush ());
  });
}

SdfField
SdfField::load (const std::string &path, const std::string &device)
{
  regularFileSize (path);
  std::ifstream f (path, std::ios::binary);
  if (!f)
    throw std::runtime_error (path + ": cannot open for reading");
  FieldHeader header = readFieldHeader (f, path);
  checkHeaderFitsFile (f, header, path);
  auto impl = std::make_shared<Impl> ();
  try
  {
    impl->norm = headerNormalisation (header);
    if (header.count ("point_spacing"))
    {
      impl->point_spacing = headerNumber (header, "point_spacing");
      if (impl->point_spacing < 0)
        throw std::runtime_error ("header point_spacing is negative");
    }
    impl->model = detail::makeSdfModel (header);
  }
  catch (const std::out_of_range &)
  {
    throw std::runtime_error (path + ": header lacks a required key");
  }
  catch (const std::exception &e)
  {
    throw std::runtime_error (path + ": " + e.what ());
  }
  if (!(impl->norm.scale > 0) || !impl->norm.centre.allFinite ())
    throw std::runtime_error (path + ": invalid normalisation");
  readTensors (f, header, *impl->model, path);
  impl->device = detail::parseDevice (device);
  impl->model->to (impl->device);
  return SdfField (impl);
}

} // namespace pcl_neural_sdf
