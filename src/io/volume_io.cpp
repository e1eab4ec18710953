#include <pcl_neural_sdf/io/atomic_file.h>
#include <pcl_neural_sdf/io/volume_io.h>

#include <vtkImageData.h>
#include <vtkPointData.h>
#include <vtkSmartPointer.h>
#include <vtkUnsignedIntArray.h>
#include <vtkXMLImageDataWriter.h>

#include <fstream>
#include <stdexcept>

namespace pcl_neural_sdf
{
void
writeCountVolume (const std::string &path, const CountVolumeView &v, const std::string &name)
{
  const std::string ext = lowerExtension (path);
  if (ext != ".vti" && ext != ".mha")
    throw std::runtime_error (path + ": unsupported volume format (use .vti or .mha)");
  if (v.dims.minCoeff () < 1 || v.values.size () != std::size_t (v.dims.x ()) * v.dims.y () * v.dims.z ())
    throw std::runtime_error (path + ": the values do not fill the " + std::to_string (v.dims.x ()) + "x" +
                              std::to_string (v.dims.y ()) + "x" + std::to_string (v.dims.z ()) + " grid");
  writeAtomically (path, [&] (const std::string &tmp) {
    if (ext == ".vti")
    {
      auto img = vtkSmartPointer<vtkImageData>::New ();
      img->SetDimensions (v.dims.x (), v.dims.y (), v.dims.z ());
      img->SetSpacing (v.spacing, v.spacing, v.spacing);
      img->SetOrigin (v.origin.x (), v.origin.y (), v.origin.z ());
      auto arr = vtkSmartPointer<vtkUnsignedIntArray>::New ();
      arr->SetName (name.c_str ());
      // VTK only reads the array (the writer); save = 1: it does not free our memory
      arr->SetArray (const_cast<std::uint32_t *> (v.values.data ()), static_cast<vtkIdType> (v.values.size ()), 1);
      img->GetPointData ()->SetScalars (arr);
      auto w = vtkSmartPointer<vtkXMLImageDataWriter>::New ();
      w->SetFileName (tmp.c_str ());
      w->SetInputData (img);
      return w->Write () == 1;
    }
    std::ofstream f (tmp, std::ios::binary);
    f << "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\nCompressedData = False\n"
      << "TransformMatrix = 1 0 0 0 1 0 0 0 1\nOffset = " << v.origin.x () << " " << v.origin.y () << " " << v.origin.z ()
      << "\nElementSpacing = " << v.spacing << " " << v.spacing << " " << v.spacing << "\nDimSize = " << v.dims.x () << " "
      << v.dims.y () << " " << v.dims.z () << "\nElementType = MET_UINT\nElementDataFile = LOCAL\n";
    f.write (reinterpret_cast<const char *> (v.values.data ()), std::streamsize (v.values.size () * sizeof (std::uint32_t)));
    return bool (f.flush ());
  });
}
} // namespace pcl_neural_sdf
