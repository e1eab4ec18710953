# The repository speaks of the product, not of its history: no tracked file names a development session or the
# specification's sections or the tracker's issue numbers (neither is in the repository). Skips outside a git checkout.
execute_process(COMMAND git -C ${SRC} rev-parse --is-inside-work-tree RESULT_VARIABLE not_git OUTPUT_QUIET ERROR_QUIET)
if(not_git)
  message("skipped: ${SRC} is not a git checkout")
  return()
endif()
execute_process(COMMAND git -C ${SRC} grep -n -E "[Ss]essions?[ -][0-9]|[Tt]his session|SPEC[ ]§|[Ii]ssues? ?#?[0-9]" OUTPUT_VARIABLE hits RESULT_VARIABLE none)
if(none EQUAL 0)
  message(FATAL_ERROR "history words in tracked files:\n${hits}")
endif()
message("no history words")
