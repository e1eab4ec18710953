# libFuzzer binaries, one per target (scripts/fuzz.sh configures a clang-14 build with
# -DPCL_NEURAL_SDF_FUZZ=ON and -fsanitize=fuzzer-no-link,address,undefined for everything). The targets are compiled
# once; each binary adds the entry point for its own target (fuzz_support.cpp with PNS_FUZZ_TARGET_NAME).
add_library(pns_fuzz_targets OBJECT fuzz_targets.cpp)
target_link_libraries(pns_fuzz_targets PRIVATE pcl_neural_sdf_calibration)
foreach(t ${PNS_FUZZ_TARGETS})
  add_executable(fuzz_${t} fuzz_support.cpp $<TARGET_OBJECTS:pns_fuzz_targets>)
  target_compile_definitions(fuzz_${t} PRIVATE PNS_FUZZ_TARGET_NAME="${t}")
  target_link_libraries(fuzz_${t} PRIVATE pcl_neural_sdf_calibration)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
