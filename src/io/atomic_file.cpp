#include <pcl_neural_sdf/io/atomic_file.h>
#include <pcl_neural_sdf/io/file_read.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <sys/stat.h>
#include <unistd.h>

namespace pcl_neural_sdf
{
namespace
{
std::string
folderOf (const std::string &path)
{
  const auto slash = path.find_last_of ('/');
  return slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr (0, slash));
}

// Temporaries a signal handler may have to remove: fixed slots (no allocation, no lock in the handler); a slot's path
// is written before its flag is raised.
constexpr int kTemporarySlots = 1024;  // a PNG sequence writes one file per frame
constexpr std::size_t kTemporaryPathMax = 4096;
struct TemporarySlot
{
  std::atomic<bool> used{false};
  char path[kTemporaryPathMax];
};
TemporarySlot g_temporaries[kTemporarySlots];
std::mutex g_temporaries_lock;

int
registerTemporary (const std::string &tmp)
{
  if (tmp.size () >= kTemporaryPathMax)
    return -1;
  std::lock_guard<std::mutex> guard (g_temporaries_lock);
  for (int i = 0; i < kTemporarySlots; ++i)
    if (!g_temporaries[i].used.load (std::memory_order_acquire))
    {
      std::memcpy (g_temporaries[i].path, tmp.c_str (), tmp.size () + 1);
      g_temporaries[i].used.store (true, std::memory_order_release);
      return i;
    }
  return -1;  // more than 1024 outputs in flight: such a temporary is not removed on a signal
}

void
releaseTemporary (int slot)
{
  if (slot >= 0)
    g_temporaries[slot].used.store (false, std::memory_order_release);
}

struct PendingOutput
{
  std::string temporary, path;
  int slot;
};
struct OpenSet
{
  std::mutex lock;
  bool open = false;
  std::vector<PendingOutput> pending;
};
OpenSet &
openSet ()
{
  static OpenSet s;
  return s;
}

extern "C" void
onTerminatingSignal (int signal)
{
  removeTemporariesAndExit (signal);
}
} // namespace

OutputSet::OutputSet ()
{
  OpenSet &s = openSet ();
  std::lock_guard<std::mutex> guard (s.lock);
  if (s.open)
    throw std::logic_error ("OutputSet: one set at a time");
  s.open = true;
}

OutputSet::~OutputSet ()
{
  OpenSet &s = openSet ();
  std::lock_guard<std::mutex> guard (s.lock);
  for (const PendingOutput &p : s.pending)
  {
    std::remove (p.temporary.c_str ());
    releaseTemporary (p.slot);
  }
  s.pending.clear ();
  s.open = false;
}

void
OutputSet::commit ()
{
  OpenSet &s = openSet ();
  std::lock_guard<std::mutex> guard (s.lock);
  for (std::size_t i = 0; i < s.pending.size (); ++i)
  {
    const PendingOutput &p = s.pending[i];
    if (std::rename (p.temporary.c_str (), p.path.c_str ()) != 0)
    {
      const std::string path = p.path;
      s.pending.erase (s.pending.begin (), s.pending.begin () + std::ptrdiff_t (i));  // the rest removed by ~OutputSet
      throw std::runtime_error (path + ": cannot move the written file into place");
    }
    releaseTemporary (p.slot);
  }
  s.pending.clear ();
}

void
removeTemporariesOnSignals ()
{
  std::signal (SIGTERM, onTerminatingSignal);
  std::signal (SIGHUP, onTerminatingSignal);
  std::signal (SIGINT, onTerminatingSignal);
}

void
removeTemporariesAndExit (int signal)
{
  for (TemporarySlot &t : g_temporaries)
    if (t.used.load (std::memory_order_acquire))
      ::unlink (t.path);
  std::signal (signal, SIG_DFL);
  sigset_t mask;  // the signal is blocked while its handler runs: unblock it so that it ends the process now
  sigemptyset (&mask);
  sigaddset (&mask, signal);
  sigprocmask (SIG_UNBLOCK, &mask, nullptr);
  std::raise (signal);
  ::_exit (128 + signal);
}

std::string
lowerExtension (const std::string &path)
{
  const auto dot = path.find_last_of ('.');
  const auto slash = path.find_last_of ('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash))
    return "";
  std::string e = path.substr (dot);
  std::transform (e.begin (), e.end (), e.begin (), [] (unsigned char c) { return std::tolower (c); });
  return e;
}

std::string
temporaryName (const std::string &path)
{
  const auto slash = path.find_last_of ('/');
  const std::string dir = slash == std::string::npos ? "" : path.substr (0, slash + 1);
  const std::string base = slash == std::string::npos ? path : path.substr (slash + 1);
  const std::string tail = ".partial." + std::to_string (::getpid ()) + lowerExtension (path);
  // Within NAME_MAX (255 bytes): a valid 244-character output name must not fail for its hidden temporary's length.
  const std::size_t room = 255 - 1 - tail.size ();
  return dir + "." + (base.size () > room ? base.substr (0, room) : base) + tail;
}

void
writeAtomically (const std::string &path, const std::function<bool (const std::string &temporary)> &write)
{
  if (isInputOfThisRun (path))
    throw std::runtime_error (path + ": is one of this run's inputs: not overwritten (write the output elsewhere)");
  OpenSet &set = openSet ();
  {
    std::lock_guard<std::mutex> guard (set.lock);
    for (const PendingOutput &p : set.pending)
      if (p.path == path)
        throw std::runtime_error (path + ": named twice as an output of this run");
  }
  const std::string tmp = temporaryName (path);
  const int slot = registerTemporary (tmp);
  const auto discard = [&] {
    std::remove (tmp.c_str ());
    releaseTemporary (slot);
  };
  bool ok = false;
  try
  {
    ok = write (tmp);
  }
  catch (...)
  {
    discard ();
    throw;
  }
  if (!ok)
  {
    discard ();
    throw std::runtime_error (path + ": cannot write");
  }
  {
    std::lock_guard<std::mutex> guard (set.lock);
    if (set.open)
    {
      set.pending.push_back ({tmp, path, slot});
      return;
    }
  }
  if (std::rename (tmp.c_str (), path.c_str ()) != 0)
  {
    discard ();
    throw std::runtime_error (path + ": cannot move the written file into place");
  }
  releaseTemporary (slot);
}

void
writeFileAtomically (const std::string &path, const std::string &bytes)
{
  writeAtomically (path, [&] (const std::string &tmp) {
    std::ofstream f (tmp, std::ios::binary);
    return f && f.write (bytes.data (), std::streamsize (bytes.size ())) && f.flush ();
  });
}

void
checkWritable (const std::string &path, const std::vector<std::string> &extensions)
{
  struct stat st;
  if (::stat (path.c_str (), &st) == 0 && S_ISDIR (st.st_mode))  // first: a folder has no extension to complain about
    throw std::runtime_error (path + ": is a directory, not an output file");
  const std::string ext = lowerExtension (path);
  if (!extensions.empty () && std::find (extensions.begin (), extensions.end (), ext) == extensions.end ())
  {
    std::string list;
    for (const auto &e : extensions)
      list += (list.empty () ? "" : ", ") + e;
    throw std::runtime_error (path + ": unsupported output format '" + ext + "' (use " + list + ")");
  }
  const std::string tmp = temporaryName (path);
  std::ofstream f (tmp);
  if (!f)
    throw std::runtime_error (path + ": cannot write in folder '" + folderOf (path) + "'");
  f.close ();
  std::remove (tmp.c_str ());
}
} // namespace pcl_neural_sdf
