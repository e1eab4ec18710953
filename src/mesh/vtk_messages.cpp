#include "mesh/vtk_messages.h"

#include <vtkLogger.h>
#include <vtkObject.h>

namespace pcl_neural_sdf
{
void
setVtkMessages (bool on)
{
  vtkObject::SetGlobalWarningDisplay (on ? 1 : 0);
  vtkLogger::SetStderrVerbosity (on ? vtkLogger::VERBOSITY_INFO : vtkLogger::VERBOSITY_OFF);
}

QuietReaders::QuietReaders () : saved_ (pcl::console::getVerbosityLevel ())
{
  if (saved_ < pcl::console::L_DEBUG)
  {
    pcl::console::setVerbosityLevel (pcl::console::L_ALWAYS);
    setVtkMessages (false);
  }
}

QuietReaders::~QuietReaders ()
{
  pcl::console::setVerbosityLevel (saved_);
  setVtkMessages (saved_ >= pcl::console::L_DEBUG);
}
} // namespace pcl_neural_sdf
