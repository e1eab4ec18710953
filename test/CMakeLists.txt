find_package(GTest REQUIRED)
include(GoogleTest)

# test/ mirrors the library's modules: one test program per folder (test/<module>/test_<topic>.cpp).
set(PNS_SHARED_PLUS "${PROJECT_SOURCE_DIR}/../shared/data/plus")  # real PLUS data beside the checkout; tests skip without it
function(pns_test name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE pcl_neural_sdf GTest::gtest_main)
  target_compile_options(${name} PRIVATE ${PNS_WARNINGS})
  target_compile_definitions(${name} PRIVATE PNS_SHARED_DATA="${PNS_SHARED_PLUS}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
endfunction()

pns_test(test_io io/test_io.cpp io/test_sequence_io.cpp)
target_include_directories(test_io PRIVATE ${PROJECT_SOURCE_DIR}/src)  # the per-format checks are internal
pns_test(test_filters filters/test_voxel_occupancy.cpp filters/test_oriented_normals.cpp)
pns_test(test_freehand freehand/test_eq1.cpp freehand/test_majority_occupancy.cpp freehand/test_pose_smoothing.cpp
  freehand/test_sweep_direction.cpp freehand/test_mask_sequence.cpp)
target_link_libraries(test_freehand PRIVATE OpenMP::OpenMP_CXX)  # the vote on one thread and on all
pns_test(test_sdf sdf/test_sampling.cpp sdf/test_field.cpp sdf/test_presets.cpp)
# test_losses reaches into the library's internal LibTorch headers; the others use the public API only.
pns_test(test_losses sdf/test_losses.cpp sdf/test_grid_field.cpp)
target_include_directories(test_losses PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(test_losses PRIVATE ${TORCH_LIBRARIES})
pns_test(test_evaluation evaluation/test_topology.cpp evaluation/test_surface_distance.cpp evaluation/test_curvature.cpp
  evaluation/test_contour_overlap.cpp)
pns_test(test_meshing meshing/test_iso_surface.cpp meshing/test_sdf_mesher.cpp meshing/test_mesh_trimming.cpp
         meshing/test_mesh_projection.cpp)
pns_test(test_surface surface/test_neural_implicit_surface.cpp surface/test_torus_end_to_end.cpp)
pns_test(test_simulation simulation/test_sweep_simulator.cpp simulation/test_phantom.cpp)
pns_test(test_reconstruction reconstruction/test_freehand_reconstruction.cpp reconstruction/test_pose_refinement.cpp)

pns_test(test_calibration calibration/test_calibration.cpp)
target_link_libraries(test_calibration PRIVATE pcl_neural_sdf_calibration)
target_compile_definitions(test_calibration PRIVATE PCL_US_CALIBRATE_TOOL="$<TARGET_FILE:pcl_us_calibrate>")
add_dependencies(test_calibration pcl_us_calibrate)

# The tools' command-line contract.
pns_test(test_cli cli/test_command_line.cpp)
target_link_libraries(test_cli PRIVATE pcl_neural_sdf_cli)
pns_test(test_tools tools/test_tools.cpp)
target_compile_definitions(test_tools PRIVATE PCL_NEURAL_SURFACE_TOOL="$<TARGET_FILE:pcl_neural_surface>"
  PCL_US_SIMULATE_TOOL="$<TARGET_FILE:pcl_us_simulate>" PCL_US_RECONSTRUCT_TOOL="$<TARGET_FILE:pcl_us_reconstruct>"
  PCL_ISO_SURFACE_TOOL="$<TARGET_FILE:pcl_iso_surface>" PCL_MESH_DISTANCE_TOOL="$<TARGET_FILE:pcl_mesh_distance>"
  PCL_MESH_TOPOLOGY_TOOL="$<TARGET_FILE:pcl_mesh_topology>" PCL_MESH_CURVATURE_TOOL="$<TARGET_FILE:pcl_mesh_curvature>"
  PCL_CONTOUR_OVERLAP_TOOL="$<TARGET_FILE:pcl_contour_overlap>" PCL_MESH_RENDER_TOOL="$<TARGET_FILE:pcl_mesh_render>"
  PCL_US_CALIBRATE_TOOL="$<TARGET_FILE:pcl_us_calibrate>")
add_dependencies(test_tools pcl_neural_surface pcl_us_simulate pcl_us_reconstruct pcl_iso_surface pcl_mesh_distance
  pcl_mesh_topology pcl_mesh_curvature pcl_contour_overlap pcl_mesh_render pcl_us_calibrate)

# The layers: no file includes a layer above its own (docs/architecture.md).
find_package(Python3 COMPONENTS Interpreter QUIET)
if(Python3_Interpreter_FOUND)
  add_test(NAME Repository.NoUpwardInclude COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/layering_check.py
           ${PROJECT_SOURCE_DIR})
endif()

# Every public header compiles alone, twice in a row (include guards), against the library's public usage
# requirements only: a public header that needs LibTorch, VTK or Ceres, or forgets an include, fails. One generated
# source per header, built by the test (not by the default build).
file(GLOB_RECURSE PNS_PUBLIC_HEADERS RELATIVE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/include/pcl_neural_sdf/*.h)
set(PNS_HEADER_SOURCES)
foreach(header ${PNS_PUBLIC_HEADERS})
  string(MAKE_C_IDENTIFIER ${header} id)
  set(source ${CMAKE_CURRENT_BINARY_DIR}/header_check/${id}.cpp)
  file(CONFIGURE OUTPUT ${source} CONTENT "#include <${header}>\n#include <${header}>\n")
  list(APPEND PNS_HEADER_SOURCES ${source})
endforeach()
add_library(pns_header_check OBJECT EXCLUDE_FROM_ALL ${PNS_HEADER_SOURCES})
target_link_libraries(pns_header_check PRIVATE pcl_neural_sdf)
target_compile_options(pns_header_check PRIVATE ${PNS_WARNINGS})
add_test(NAME Headers.EachPublicHeaderCompilesAlone
  COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target pns_header_check --parallel 2)

# Tracked files speak of the product, not of its history.
add_test(NAME Repository.NoSessionOrSpecSectionWords
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/history_words_check.cmake)

# The installed package works for another CMake project.
add_test(NAME PackageConfig.FindPackageAndLink
  COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR} -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/package_consumer
          -DWORK=${CMAKE_CURRENT_BINARY_DIR}/package_consumer_work -P ${CMAKE_CURRENT_SOURCE_DIR}/package_consumer/check.cmake)

# Fuzz-target replay: every seed and every input a fuzzer once crashed on (test/fuzz/corpus, test/fuzz/regressions)
# through the same targets scripts/fuzz.sh fuzzes, in this (gcc, unsanitised) build.
add_executable(fuzz_replay fuzz/fuzz_targets.cpp fuzz/fuzz_support.cpp fuzz/fuzz_replay.cpp)
target_link_libraries(fuzz_replay PRIVATE pcl_neural_sdf_calibration)
target_compile_options(fuzz_replay PRIVATE ${PNS_WARNINGS})
foreach(t ${PNS_FUZZ_TARGETS})
  add_test(NAME FuzzReplay.${t} COMMAND fuzz_replay ${t} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${t}
           ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/regressions/${t})
  set_tests_properties(FuzzReplay.${t} PROPERTIES PASS_REGULAR_EXPRESSION "no crash" ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
endforeach()

# The C++ example (examples/freehand_to_mesh.cpp) on a simulated sweep: sequence → mesh → distance to the truth.
if(TARGET freehand_to_mesh AND TARGET pcl_us_simulate)
  add_test(NAME Example.FreehandToMesh
    COMMAND ${CMAKE_COMMAND} -DSIMULATE=$<TARGET_FILE:pcl_us_simulate> -DEXAMPLE=$<TARGET_FILE:freehand_to_mesh>
            -DWORK=${CMAKE_CURRENT_BINARY_DIR}/example_work -P ${CMAKE_CURRENT_SOURCE_DIR}/example_check.cmake)
  set_tests_properties(Example.FreehandToMesh PROPERTIES PASS_REGULAR_EXPRESSION "CD-L1 0\\.[0-9]+ mm.*1 component\\(s\\), genus 0"
    ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
endif()

# The bad-input table, case by case against the tools (exit 1, one error line, nothing clobbered).
if(Python3_Interpreter_FOUND)
  add_test(NAME BadInput.IssueTableCaseByCase
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/bad_input_table.py ${PROJECT_BINARY_DIR})
  set_tests_properties(BadInput.IssueTableCaseByCase PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
  # The experiment workflow: plans of the default matrix and the Slurm profile, a tiny matrix run for real.
  add_test(NAME Workflow.PlansRunsReportsFailedCellsAndResumes
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/workflow/test_workflow.py ${PROJECT_BINARY_DIR})
  set_tests_properties(Workflow.PlansRunsReportsFailedCellsAndResumes PROPERTIES SKIP_RETURN_CODE 77
    ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
endif()
