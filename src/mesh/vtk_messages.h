// Third-party readers' own diagnostics: the library reports one line of its own instead.
#pragma once

#include <pcl/console/print.h>

namespace pcl_neural_sdf
{
/** Turns VTK's global warning/error display on or off. */
void setVtkMessages (bool on);

/** While alive, PCL's console output and VTK's messages are off (unless PCL's verbosity is debug or above, so `-v`
  * still shows them); restores both on destruction. */
class QuietReaders
{
public:
  QuietReaders ();
  ~QuietReaders ();
  QuietReaders (const QuietReaders &) = delete;
  QuietReaders &operator= (const QuietReaders &) = delete;

private:
  pcl::console::VERBOSITY_LEVEL saved_;
};
} // namespace pcl_neural_sdf
