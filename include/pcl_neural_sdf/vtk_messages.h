#pragma once

namespace pcl_neural_sdf
{
/** Turns VTK's global warning/error display on or off (the tools print one line of their own instead). */
void setVtkMessages (bool on);
} // namespace pcl_neural_sdf
