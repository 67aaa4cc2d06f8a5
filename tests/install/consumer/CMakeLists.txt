# A project outside revreplay that links the installed library: find_package(revreplay).
cmake_minimum_required(VERSION 3.25)
project(revreplay_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(revreplay ${REVREPLAY_WANTED} REQUIRED)  # -DREVREPLAY_WANTED=<major.minor> (install_test.sh)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE revreplay::core)
target_compile_definitions(consumer PRIVATE DATA_DIR="${REVREPLAY_DATA_DIR}")
