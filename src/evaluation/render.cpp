#include <pcl_neural_sdf/evaluation/render.h>
#include <pcl_neural_sdf/evaluation/distance_colour.h>

#include "mesh/vtk_poly_data.h"
#include <pcl_neural_sdf/io/atomic_file.h>

#include <pcl/conversions.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <vtkActor.h>
#include <vtkAxis.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkChartLegend.h>
#include <vtkChartXY.h>
#include <vtkContextScene.h>
#include <vtkContextView.h>
#include <vtkDoubleArray.h>
#include <vtkFloatArray.h>
#include <vtkLookupTable.h>
#include <vtkPNGWriter.h>
#include <vtkPen.h>
#include <vtkPlot.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkPolyDataNormals.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkSmartPointer.h>
#include <vtkTable.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkWindowToImageFilter.h>

#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace pcl_neural_sdf
{
namespace
{
void
requireDisplay (const std::string &path)
{
  const char *d = std::getenv ("DISPLAY");
  if (!d || !*d)
    throw std::runtime_error (path + ": rendering needs an X display; run under `xvfb-run -a` (packages xvfb, xauth)");
}

void
writePng (vtkRenderWindow *win, const std::string &path)
{
  auto grab = vtkSmartPointer<vtkWindowToImageFilter>::New ();
  grab->SetInput (win);
  grab->ReadFrontBufferOff ();
  grab->Update ();
  writeAtomically (path, [&] (const std::string &tmp) {
    auto w = vtkSmartPointer<vtkPNGWriter>::New ();
    w->SetFileName (tmp.c_str ());
    w->SetInputConnection (grab->GetOutputPort ());
    w->Write ();
    return w->GetErrorCode () == 0;
  });
}
} // namespace

void
renderMeshPng (const std::string &path, const pcl::PolygonMesh &mesh, const Eigen::VectorXd &scalars, const RenderOptions &o)
{
  requireDisplay (path);
  if (std::size_t (mesh.cloud.width) * mesh.cloud.height == 0 || mesh.polygons.empty ())
    throw std::runtime_error (path + ": nothing to render (empty mesh)");
  const TriangleMesh m = TriangleMesh::fromPolygonMesh (mesh);
  if (scalars.size () != 0 && std::size_t (scalars.size ()) != m.vertices.size ())
    throw std::runtime_error (path + ": one scalar per vertex needed");
  auto poly = detail::toVtkPolyData (m);
  if (scalars.size ())
  {
    auto arr = vtkSmartPointer<vtkFloatArray>::New ();
    arr->SetName ("scalars");
    for (Eigen::Index i = 0; i < scalars.size (); ++i)
      arr->InsertNextValue (float (scalars[i]));
    poly->GetPointData ()->SetScalars (arr);
  }
  auto normals = vtkSmartPointer<vtkPolyDataNormals>::New ();
  normals->SetInputData (poly);
  normals->SplittingOff ();
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New ();
  mapper->SetInputConnection (normals->GetOutputPort ());
  auto lut = vtkSmartPointer<vtkLookupTable>::New ();
  // The project's one distance scale (distanceColour), as the coloured meshes of pcl_mesh_distance -color.
  const int entries = 256;
  lut->SetNumberOfTableValues (entries);
  lut->SetTableRange (0.0, o.scalar_max);
  for (int i = 0; i < entries; ++i)
  {
    const auto rgb = distanceColour (o.scalar_max * i / (entries - 1), o.scalar_max);
    lut->SetTableValue (i, rgb[0] / 255.0, rgb[1] / 255.0, rgb[2] / 255.0, 1.0);
  }
  mapper->SetLookupTable (lut);
  mapper->SetScalarRange (0.0, o.scalar_max);
  mapper->SetScalarVisibility (scalars.size () ? 1 : 0);
  auto actor = vtkSmartPointer<vtkActor>::New ();
  actor->SetMapper (mapper);
  if (!scalars.size ())
    actor->GetProperty ()->SetColor (0.85, 0.82, 0.75);
  auto ren = vtkSmartPointer<vtkRenderer>::New ();
  ren->AddActor (actor);
  ren->SetBackground (1, 1, 1);
  if (scalars.size ())
  {
    auto bar = vtkSmartPointer<vtkScalarBarActor>::New ();
    bar->SetLookupTable (lut);
    bar->SetTitle (o.scalar_title.c_str ());
    bar->SetNumberOfLabels (5);
    bar->GetTitleTextProperty ()->SetColor (0, 0, 0);
    bar->GetLabelTextProperty ()->SetColor (0, 0, 0);
    bar->SetWidth (0.12);
    bar->SetHeight (0.7);
    bar->SetPosition (0.86, 0.15);
    ren->AddActor2D (bar);
  }
  if (!o.title.empty ())
  {
    auto text = vtkSmartPointer<vtkTextActor>::New ();
    text->SetInput (o.title.c_str ());
    text->GetTextProperty ()->SetColor (0, 0, 0);
    text->GetTextProperty ()->SetFontSize (20);
    text->SetDisplayPosition (12, o.height - 34);
    ren->AddActor2D (text);
  }
  ren->ResetCamera ();
  ren->GetActiveCamera ()->Azimuth (o.azimuth);
  ren->GetActiveCamera ()->Elevation (o.elevation);
  ren->GetActiveCamera ()->OrthogonalizeViewUp ();
  ren->ResetCamera ();
  auto win = vtkSmartPointer<vtkRenderWindow>::New ();
  win->SetOffScreenRendering (1);
  win->AddRenderer (ren);
  win->SetSize (o.width, o.height);
  win->Render ();
  writePng (win, path);
}

void
plotCurvesPng (const std::string &path, const std::vector<std::string> &names, const std::vector<std::vector<double>> &xs,
               const std::vector<std::vector<double>> &ys, const std::string &x_title, const std::string &y_title,
               const std::string &title, int width, int height)
{
  requireDisplay (path);
  if (names.size () != xs.size () || xs.size () != ys.size () || names.empty ())
    throw std::runtime_error (path + ": one name, x and y series per curve needed");
  auto view = vtkSmartPointer<vtkContextView>::New ();
  view->GetRenderer ()->SetBackground (1, 1, 1);
  view->GetRenderWindow ()->SetOffScreenRendering (1);
  view->GetRenderWindow ()->SetSize (width, height);
  auto chart = vtkSmartPointer<vtkChartXY>::New ();
  view->GetScene ()->AddItem (chart);
  chart->SetShowLegend (true);
  chart->SetTitle (title);
  chart->GetAxis (vtkAxis::BOTTOM)->SetTitle (x_title);
  chart->GetAxis (vtkAxis::LEFT)->SetTitle (y_title);
  const unsigned char colours[6][3] = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44}, {214, 39, 40}, {148, 103, 189}, {140, 86, 75}};
  for (std::size_t c = 0; c < names.size (); ++c)
  {
    auto table = vtkSmartPointer<vtkTable>::New ();
    auto x = vtkSmartPointer<vtkDoubleArray>::New ();
    x->SetName ("x");
    auto y = vtkSmartPointer<vtkDoubleArray>::New ();
    y->SetName (names[c].c_str ());
    for (std::size_t i = 0; i < xs[c].size () && i < ys[c].size (); ++i)
    {
      x->InsertNextValue (xs[c][i]);
      y->InsertNextValue (ys[c][i]);
    }
    table->AddColumn (x);
    table->AddColumn (y);
    vtkPlot *line = chart->AddPlot (vtkChart::LINE);
    line->SetInputData (table, 0, 1);
    line->SetColor (colours[c % 6][0], colours[c % 6][1], colours[c % 6][2], 255);
    line->SetWidth (2.0);
  }
  view->GetRenderWindow ()->Render ();
  writePng (view->GetRenderWindow (), path);
}
} // namespace pcl_neural_sdf
