cmake_minimum_required(VERSION 3.18)
# VTK 9.1's config needs the C language enabled.
project(pcl_neural_sdf VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PCL_NEURAL_SDF_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PCL_NEURAL_SDF_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(PCL_NEURAL_SDF_BUILD_TOOLS "Build the pcl_* command-line tools" ON)
option(PCL_NEURAL_SDF_BUILD_EXAMPLES "Build the example programs of examples/" ON)
option(PCL_NEURAL_SDF_FUZZ "Build the libFuzzer binaries of test/fuzz (clang; see scripts/fuzz.sh)" OFF)

include(GNUInstallDirs)

find_package(PCL REQUIRED COMPONENTS common io kdtree search surface registration)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(Torch REQUIRED)
find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel FiltersCore FiltersGeneral IOImage IOXML IOGeometry
  IOPLY IOLegacy ImagingGeneral ImagingMorphological RenderingCore RenderingOpenGL2 RenderingAnnotation
  RenderingFreeType RenderingContext2D RenderingContextOpenGL2 ChartsCore ViewsContext2D InteractionStyle)
find_package(ZLIB REQUIRED)
find_package(Boost REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Ceres REQUIRED)

set(PNS_WARNINGS -Wall -Wextra)

# ---- the library -----------------------------------------------------------------------------
add_library(pcl_neural_sdf SHARED
  src/mesh/triangle_mesh.cpp
  src/mesh/weld.cpp
  src/mesh/components.cpp
  src/mesh/winding_number.cpp
  src/mesh/point_spread.cpp
  src/mesh/memory_limit.cpp
  src/mesh/vtk_poly_data.cpp
  src/mesh/vtk_messages.cpp
  src/mesh/marching_cubes.cpp
  src/mesh/point_bins.cpp
  src/mesh/distance_transform.cpp
  src/io/atomic_file.cpp
  src/io/file_read.cpp
  src/io/printable.cpp
  src/io/stl_file.cpp
  src/io/obj_file.cpp
  src/io/pcd_file.cpp
  src/io/ply_file.cpp
  src/io/mesh_io.cpp
  src/io/legacy_vtk_mesh.cpp
  src/io/poly_data_file.cpp
  src/io/cloud_io.cpp
  src/io/xml_file.cpp
  src/io/tracked_sequence.cpp
  src/io/volume_io.cpp
  src/io/json_writer.cpp
  src/io/metaimage_sequence.cpp
  src/io/nrrd_sequence.cpp
  src/io/png_sequence.cpp
  src/io/plus_config.cpp
  src/io/fcal_results.cpp
  src/io/tracked_points_csv.cpp
  src/sdf/sdf_options.cpp
  src/sdf/sdf_presets.cpp
  src/sdf/query_sampling.cpp
  src/sdf/normalisation.cpp
  src/sdf/sdf_network.cpp
  src/sdf/losses.cpp
  src/sdf/sdf_field.cpp
  src/sdf/sdf_trainer.cpp
  src/sdf/network_field_trainer.cpp
  src/sdf/grid_field_trainer.cpp
  src/sdf/grid_pull.cpp
  src/sdf/grid_warm_start.cpp
  src/sdf/grid_sdf.cpp
  src/meshing/sdf_mesher.cpp
  src/meshing/mesh_trimming.cpp
  src/meshing/mesh_projection.cpp
  src/evaluation/mesh_topology.cpp
  src/evaluation/surface_distance.cpp
  src/evaluation/gaussian_curvature.cpp
  src/evaluation/curvature_report.cpp
  src/evaluation/contour_overlap.cpp
  src/evaluation/render.cpp
  src/evaluation/distance_colour.cpp
  src/evaluation/mesh_alignment.cpp
  src/meshing/iso_surface.cpp
  src/freehand/tracking_jumps.cpp
  src/freehand/pose_smoothing.cpp
  src/freehand/mask_to_points.cpp
  src/freehand/sweep_direction.cpp
  src/freehand/majority_occupancy.cpp
  src/freehand/mask_sequence.cpp
  src/freehand/sweep_pixels.cpp
  src/filters/voxel_occupancy.cpp
  src/filters/oriented_normals.cpp
  src/simulation/phantom.cpp
  src/simulation/sweep_simulator.cpp
  src/surface/neural_implicit_surface.cpp
  src/reconstruction/freehand_reconstruction.cpp
  src/reconstruction/pose_refinement.cpp
)
add_library(pcl_neural_sdf::pcl_neural_sdf ALIAS pcl_neural_sdf)
target_include_directories(pcl_neural_sdf
  PUBLIC  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
          $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# Third-party headers as system headers: their warnings are not ours to fix.
target_include_directories(pcl_neural_sdf SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_compile_definitions(pcl_neural_sdf PUBLIC ${PCL_DEFINITIONS})
target_compile_options(pcl_neural_sdf PRIVATE ${PNS_WARNINGS})
# GCC 12 reports a false -Warray-bounds inside Eigen's Umeyama (used by PCL's ICP), inlined into our code.
set_source_files_properties(src/evaluation/mesh_alignment.cpp PROPERTIES COMPILE_OPTIONS -Wno-array-bounds)
# LibTorch, VTK, Ceres and OpenMP are private: public headers never include them (pimpl).
target_link_libraries(pcl_neural_sdf
  PUBLIC  ${PCL_LIBRARIES} Eigen3::Eigen
  PRIVATE ${TORCH_LIBRARIES} ${VTK_LIBRARIES} OpenMP::OpenMP_CXX ZLIB::ZLIB ${CMAKE_DL_LIBS})
set_target_properties(pcl_neural_sdf PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 0)
vtk_module_autoinit(TARGETS pcl_neural_sdf MODULES ${VTK_LIBRARIES})

# Calibration is its own library: Debian's Ceres pulls in ATLAS's libf77blas, whose sgemm_ then wins over OpenBLAS
# for LibTorch in the same process (measured: the small_network preset's step 3× slower). Only pcl_us_calibrate links it.
# A library beside the core one: shared, versioned, linked to the core, exported as pcl_neural_sdf::<name>.
function(pns_companion_library name)
  add_library(${name} SHARED ${ARGN})
  add_library(pcl_neural_sdf::${name} ALIAS ${name})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_compile_options(${name} PRIVATE ${PNS_WARNINGS})
  target_link_libraries(${name} PUBLIC pcl_neural_sdf)
  set_target_properties(${name} PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 0)
endfunction()
pns_companion_library(pcl_neural_sdf_calibration
  src/calibration/nwire_calibration.cpp
  src/calibration/target_calibration.cpp
  src/calibration/self_calibration.cpp
  src/calibration/calibration_report.cpp)
target_link_libraries(pcl_neural_sdf_calibration PRIVATE Ceres::ceres)

# The command-line kit (option docs and tables of the library's settings, CommandLine, help, Slicer XML, JSON outputs,
# phase timing): every pcl_* tool is a main() over it. Internal (src/cli/, not installed): the library's API is what a
# C++ user needs; the kit is how our tools read options.
add_library(pcl_neural_sdf_cli STATIC
  src/cli/option_doc.cpp
  src/cli/tool_common.cpp
  src/cli/neural_options.cpp
  src/cli/freehand_input.cpp
  src/cli/evaluation_options.cpp)
target_include_directories(pcl_neural_sdf_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(pcl_neural_sdf_cli PRIVATE ${PNS_WARNINGS})
target_link_libraries(pcl_neural_sdf_cli PUBLIC pcl_neural_sdf)

# ---- tools -----------------------------------------------------------------------------------
set(PNS_TOOLS pcl_neural_surface pcl_us_simulate pcl_us_reconstruct pcl_iso_surface pcl_mesh_distance pcl_mesh_topology
  pcl_mesh_curvature pcl_contour_overlap pcl_mesh_render pcl_us_calibrate)
if(PCL_NEURAL_SDF_BUILD_TOOLS)
  foreach(tool ${PNS_TOOLS})
    add_executable(${tool} tools/${tool}.cpp)
    target_compile_options(${tool} PRIVATE ${PNS_WARNINGS})
    target_link_libraries(${tool} PRIVATE pcl_neural_sdf_cli)
  endforeach()
  target_link_libraries(pcl_us_calibrate PRIVATE pcl_neural_sdf_calibration)
  install(TARGETS ${PNS_TOOLS} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# ---- examples: the library used from C++, as a user would ------------------------------------------
if(PCL_NEURAL_SDF_BUILD_EXAMPLES)
  add_executable(freehand_to_mesh examples/freehand_to_mesh.cpp)
  target_compile_options(freehand_to_mesh PRIVATE ${PNS_WARNINGS})
  target_link_libraries(freehand_to_mesh PRIVATE pcl_neural_sdf)
endif()

# The readers' fuzz targets (test/fuzz/fuzz_targets.cpp): replayed by the tests, fuzzed by scripts/fuzz.sh.
set(PNS_FUZZ_TARGETS mha nrrd plus_config fcal_results point_csv mesh_ply mesh_stl mesh_obj mesh_vtk cloud_pcd cloud_ply
  cloud_xyz cloud_normals_pcd cloud_normals_ply cloud_normals_xyz nsdf)

# ---- tests and benchmarks --------------------------------------------------------------------
if(PCL_NEURAL_SDF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(test)
endif()
if(PCL_NEURAL_SDF_FUZZ)
  add_subdirectory(test/fuzz)
endif()
if(PCL_NEURAL_SDF_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(benchmarks)
  endif()
endif()

# ---- install and package config --------------------------------------------------------------
include(CMakePackageConfigHelpers)
install(TARGETS pcl_neural_sdf pcl_neural_sdf_calibration EXPORT pcl_neural_sdfTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/pcl_neural_sdf DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT pcl_neural_sdfTargets NAMESPACE pcl_neural_sdf::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_neural_sdf)
configure_package_config_file(cmake/pcl_neural_sdfConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/pcl_neural_sdfConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_neural_sdf)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/pcl_neural_sdfConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/pcl_neural_sdfConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/pcl_neural_sdfConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_neural_sdf)
