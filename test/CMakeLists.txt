find_package(GTest REQUIRED)
include(GoogleTest)

# test_losses reaches into the library's internal LibTorch headers; the others use the public API only.
add_executable(test_losses test_losses.cpp)
target_include_directories(test_losses PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(test_losses PRIVATE pcl_neural_sdf ${TORCH_LIBRARIES} GTest::gtest_main)

add_executable(test_core test_core.cpp)
target_link_libraries(test_core PRIVATE pcl_neural_sdf GTest::gtest_main)

add_executable(test_reconstruction test_reconstruction.cpp)
target_link_libraries(test_reconstruction PRIVATE pcl_neural_sdf GTest::gtest_main)

add_executable(test_evaluation test_evaluation.cpp)
target_link_libraries(test_evaluation PRIVATE pcl_neural_sdf GTest::gtest_main)

add_executable(test_freehand test_freehand.cpp)
target_link_libraries(test_freehand PRIVATE pcl_neural_sdf GTest::gtest_main)
# Real PLUS data lives beside the checkout (../shared); the tests skip when it is absent.
target_compile_definitions(test_freehand PRIVATE PNS_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data/plus")

add_executable(test_calibration test_calibration.cpp)
target_link_libraries(test_calibration PRIVATE pcl_neural_sdf_calibration GTest::gtest_main)
target_compile_definitions(test_calibration PRIVATE PNS_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data/plus"
  PCL_US_CALIBRATE_TOOL="$<TARGET_FILE:pcl_us_calibrate>")
add_dependencies(test_calibration pcl_us_calibrate)

add_executable(test_tools test_tools.cpp)
target_link_libraries(test_tools PRIVATE pcl_neural_sdf GTest::gtest_main)
target_compile_definitions(test_tools PRIVATE PCL_NEURAL_SURFACE_TOOL="$<TARGET_FILE:pcl_neural_surface>"
  PCL_US_SIMULATE_TOOL="$<TARGET_FILE:pcl_us_simulate>" PCL_US_RECONSTRUCT_TOOL="$<TARGET_FILE:pcl_us_reconstruct>"
  PCL_ISO_SURFACE_TOOL="$<TARGET_FILE:pcl_iso_surface>" PCL_MESH_DISTANCE_TOOL="$<TARGET_FILE:pcl_mesh_distance>"
  PCL_MESH_TOPOLOGY_TOOL="$<TARGET_FILE:pcl_mesh_topology>" PCL_MESH_CURVATURE_TOOL="$<TARGET_FILE:pcl_mesh_curvature>"
  PCL_CONTOUR_OVERLAP_TOOL="$<TARGET_FILE:pcl_contour_overlap>" PCL_MESH_RENDER_TOOL="$<TARGET_FILE:pcl_mesh_render>"
  PCL_US_CALIBRATE_TOOL="$<TARGET_FILE:pcl_us_calibrate>" PNS_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data/plus")
add_dependencies(test_tools pcl_neural_surface pcl_us_simulate pcl_us_reconstruct pcl_iso_surface pcl_mesh_distance
  pcl_mesh_topology pcl_mesh_curvature pcl_contour_overlap pcl_mesh_render pcl_us_calibrate)

foreach(t test_losses test_core test_reconstruction test_evaluation test_freehand test_calibration test_tools)
  target_compile_options(${t} PRIVATE ${PNS_WARNINGS})
  target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${t} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
endforeach()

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

# Tests that mirror the library's modules (test/<module>/test_<topic>.cpp) call the library directly.
add_executable(test_io io/test_io.cpp)
target_link_libraries(test_io PRIVATE pcl_neural_sdf GTest::gtest_main)
target_compile_options(test_io PRIVATE ${PNS_WARNINGS})
gtest_discover_tests(test_io DISCOVERY_TIMEOUT 60)
