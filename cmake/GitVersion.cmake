# Generates rheobed/version.hpp with the git SHA of the source tree at every build (not only at configure
# time), rewriting it only when the SHA or the dirty flag changes so that nothing rebuilds needlessly.
set(RHEOBED_VERSION_DIR "${CMAKE_BINARY_DIR}/generated")
add_custom_target(rheobed_git_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
          -DOUTPUT=${RHEOBED_VERSION_DIR}/rheobed/version.hpp
          -DVERSION=${PROJECT_VERSION}
          -P ${CMAKE_CURRENT_LIST_DIR}/WriteGitVersion.cmake
  BYPRODUCTS ${RHEOBED_VERSION_DIR}/rheobed/version.hpp
  COMMENT "Recording the git SHA")
