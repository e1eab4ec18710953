# The repository speaks of the product, not of its history: no tracked file names a development session or the
# specification's sections (which are not in the repository). Skips outside a git checkout.
execute_process(COMMAND git -C ${SRC} rev-parse --is-inside-work-tree RESULT_VARIABLE not_git OUTPUT_QUIET ERROR_QUIET)
if(not_git)
  message("skipped: ${SRC} is not a git checkout")
  return()
endif()
execute_process(COMMAND git -C ${SRC} grep -n -E "[Ss]ession [0-9]|SPEC[ ]§" OUTPUT_VARIABLE hits RESULT_VARIABLE none)
if(none EQUAL 0)
  message(FATAL_ERROR "history words in tracked files:\n${hits}")
endif()
message("no history words")
