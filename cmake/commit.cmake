# Writes the git commit of the source tree into OUT (millsim/commit.hpp) at every build, and
# touches the file only when the commit changed, so an unchanged tree rebuilds nothing.
# "+dirty" marks uncommitted changes; "unknown" a tree that is not a git checkout.
execute_process(COMMAND git -C "${SRC}" rev-parse --short=12 HEAD
                OUTPUT_VARIABLE commit RESULT_VARIABLE rc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT rc EQUAL 0 OR commit STREQUAL "")
  set(commit "unknown")
else()
  execute_process(COMMAND git -C "${SRC}" diff --quiet HEAD -- RESULT_VARIABLE dirty ERROR_QUIET)
  if(NOT dirty EQUAL 0)
    string(APPEND commit "+dirty")
  endif()
endif()
set(text "#pragma once\n// Generated at build time by cmake/commit.cmake.\nnamespace millsim {\ninline constexpr const char* kCommit = \"${commit}\";\n}\n")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
endif()
if(NOT old STREQUAL text)
  file(WRITE "${OUT}" "${text}")
endif()
