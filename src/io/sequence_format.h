// Internal: what the sequence readers and writers of io/ share (MetaImage, NRRD, PNG folder, PLUS config).
#pragma once

#include <pcl_neural_sdf/io/tracked_sequence.h>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace pcl_neural_sdf
{
namespace detail
{
/** Throws std::runtime_error "<path>: <what>". */
[[noreturn]] void fail (const std::string &path, const std::string &what);
std::string trim (const std::string &s);
bool endsWith (const std::string &s, const std::string &suffix);
std::string lower (std::string s);
/** 16 numbers, row-major, 12 significant digits: as PLUS writes a matrix. */
std::string formatMatrix (const Eigen::Matrix4d &m);
/** zlib or gzip data of exactly `expected` bytes; an error naming `path` otherwise. */
std::vector<std::uint8_t> inflateAll (const std::string &path, const std::uint8_t *data, std::size_t size, std::size_t expected);
/** The image sizes a header claims, checked against the bytes that follow before anything is allocated: raw data
  * must be there; deflated data expands at most 1032:1 (zlib's limit) and within zlib's 32-bit counters. */
void checkImageSize (const std::string &path, long w, long h, long n, std::size_t avail, bool compressed, const std::string &what);
std::vector<std::uint8_t> deflateAll (const std::vector<std::uint8_t> &in, bool gzip);
/** Splits "Seq_Frame0012_ProbeToTrackerTransform" into frame 12 and "ProbeToTrackerTransform". */
bool frameField (const std::string &key, int &frame, std::string &name);
void assignFrameField (TrackedSequence &seq, int frame, const std::string &name, const std::string &value,
                       const std::string &path);
struct Header
{
  std::vector<std::pair<std::string, std::string>> entries;  // in file order
  std::size_t data_offset = 0;
};
std::string readAll (const std::string &path);
/** The file's orientation kept, pixels converted to MF, transforms present and valid. */
TrackedSequence finishSequence (TrackedSequence seq, const std::string &path);
/** The per-frame fields of `seq` ("Seq_Frame0000_…<sep>…" lines) as both formats write them. */
std::string frameFieldLines (const TrackedSequence &seq, const std::string &sep);

TrackedSequence readMetaImageSequence (const std::string &path);
TrackedSequence readNrrdSequence (const std::string &path);
/** The header of each format for `seq` and its (compressed or raw) `payload` of `payload_size` bytes. */
std::string metaImageHeader (const TrackedSequence &seq, bool compress, std::size_t payload_size);
std::string nrrdHeader (const TrackedSequence &seq, bool compress);
} // namespace detail
} // namespace pcl_neural_sdf
