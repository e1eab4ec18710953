# Runs examples/freehand_to_mesh on a simulated sphere sweep (ISO-surface: seconds) and prints its report.
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
execute_process(COMMAND ${SIMULATE} ${WORK} -phantom sphere -seed 3 RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "pcl_us_simulate failed: ${err}")
endif()
execute_process(COMMAND ${EXAMPLE} ${WORK}/sphere.igs.mha ${WORK}/sphere_config.xml ${WORK}/sphere_truth.ply
                        ${WORK}/sphere_iso.ply iso
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}")
if(NOT rc EQUAL 0 OR NOT EXISTS ${WORK}/sphere_iso.ply)
  message(FATAL_ERROR "freehand_to_mesh failed (${rc}): ${err}")
endif()
