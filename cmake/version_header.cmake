# Writes generated/version.hpp from src/version.hpp.in with the project version and the git
# revision of the source tree *at build time* (run by the revreplay_version target on every
# build, so the revision in manifests never goes stale after a commit). configure_file rewrites
# the header only when its content changes, so an unchanged revision rebuilds nothing.
#   cmake -DSRC=<source dir> -DIN=<version.hpp.in> -DOUT=<version.hpp> -DPROJECT_VERSION=<x.y.z> -P version_header.cmake
execute_process(COMMAND git describe --always --dirty --abbrev=12
                WORKING_DIRECTORY ${SRC}
                OUTPUT_VARIABLE REVREPLAY_GIT_REV OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT REVREPLAY_GIT_REV)
  set(REVREPLAY_GIT_REV "unknown")
endif()
configure_file(${IN} ${OUT} @ONLY)
