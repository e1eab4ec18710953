add_executable(bench_core bench_core.cpp)
target_include_directories(bench_core PRIVATE ${PROJECT_SOURCE_DIR}/test)
target_link_libraries(bench_core PRIVATE pcl_neural_sdf benchmark::benchmark)
target_compile_options(bench_core PRIVATE ${PNS_WARNINGS})

# pcl::Poisson on a surface cloud, the reference docs/benchmarks.md compares the default with.
add_executable(poisson_reference poisson_reference.cpp)
target_link_libraries(poisson_reference PRIVATE pcl_neural_sdf)
target_compile_options(poisson_reference PRIVATE ${PNS_WARNINGS})
