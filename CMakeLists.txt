cmake_minimum_required(VERSION 3.25)
project(revreplay VERSION 0.4.0 LANGUAGES C CXX)

# C is enabled because SUNDIALS' exported targets (nvecopenmp) need it.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(REVREPLAY_NATIVE "Optimise for this machine's CPU (-march=native); the default is baseline x86-64" OFF)
option(REVREPLAY_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(REVREPLAY_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(REVREPLAY_BENCH "Build Google Benchmark targets" ON)
option(REVREPLAY_PYTHON "Build the Python module (pybind11)" ON)

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
# No fused multiply-add contraction (GCC contracts by default in C++ whenever the target has FMA):
# every operation is rounded as written, so a -march=native build gives the same bits as the
# portable one (docs/numerics.md, "Same results on every build").
add_compile_options(-ffp-contract=off)
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  # -fno-trapping-math lets GCC if-convert comparisons, so the model's exp loops vectorise; it
  # does not change any result (no reassociation, no fast-math).
  add_compile_options(-O3 -fopenmp-simd -fno-trapping-math)
  if(REVREPLAY_NATIVE)
    add_compile_options(-march=native)
    add_compile_definitions(REVREPLAY_NATIVE_BUILD)
  endif()
endif()
if(REVREPLAY_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(REVREPLAY_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(SUNDIALS 6.4 REQUIRED COMPONENTS cvode nvecserial sunlinsolspgmr sunnonlinsolfixedpoint sunnonlinsolnewton)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(Threads REQUIRED)
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(HDF5 1.10 REQUIRED COMPONENTS C)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
include(cmake/ros.cmake)  # REVREPLAY_ROS=AUTO|ON|OFF -> REVREPLAY_HAVE_ROS (src/ros/)

add_subdirectory(src)
# The Python module; not under the sanitizers or the fuzzer (python3 itself is not instrumented).
if(REVREPLAY_PYTHON AND NOT REVREPLAY_SANITIZE AND NOT REVREPLAY_FUZZ)
  add_subdirectory(python)
endif()

# Install: bin/revreplay, lib/librevreplay.a + include/revreplay + lib/cmake/revreplay (the
# revreplay::core package), and share/revreplay (presets, trajectories, sweep configs, the
# figure, report and SLURM scripts, the main job). docs/install.md.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(REVREPLAY_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/revreplay)
set(REVREPLAY_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/revreplay)
install(EXPORT revreplayTargets NAMESPACE revreplay:: DESTINATION ${REVREPLAY_INSTALL_CMAKEDIR})
configure_package_config_file(cmake/revreplayConfig.cmake.in ${CMAKE_BINARY_DIR}/revreplayConfig.cmake
  INSTALL_DESTINATION ${REVREPLAY_INSTALL_CMAKEDIR} PATH_VARS REVREPLAY_INSTALL_DATADIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/revreplayConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/revreplayConfig.cmake ${CMAKE_BINARY_DIR}/revreplayConfigVersion.cmake
        DESTINATION ${REVREPLAY_INSTALL_CMAKEDIR})
install(DIRECTORY models/ DESTINATION ${REVREPLAY_INSTALL_DATADIR}/models FILES_MATCHING PATTERN "*.ini")
install(DIRECTORY validation/ DESTINATION ${REVREPLAY_INSTALL_DATADIR}/validation
        FILES_MATCHING PATTERN "*.csv" PATTERN "*.ini" PATTERN "*.py")
install(DIRECTORY experiments/ DESTINATION ${REVREPLAY_INSTALL_DATADIR}/experiments
        FILES_MATCHING PATTERN "*.ini" PATTERN "*.py" PATTERN "*.sbatch")
install(PROGRAMS experiments/fig4.sh DESTINATION ${REVREPLAY_INSTALL_DATADIR}/experiments)
# The scripts in experiments/ import revreplay.results (pure Python) from ../python, as in the
# source tree, with or without the compiled module.
install(DIRECTORY python/revreplay/ DESTINATION ${REVREPLAY_INSTALL_DATADIR}/python/revreplay FILES_MATCHING PATTERN "*.py")
install(PROGRAMS scripts/main.sh DESTINATION ${REVREPLAY_INSTALL_DATADIR}/scripts)
install(FILES README.md LICENSE CITATION.cff CHANGELOG.md DESTINATION ${CMAKE_INSTALL_DOCDIR})

if(REVREPLAY_FUZZ)
  add_subdirectory(tests/fuzz)
else()
  include(CTest)
  if(BUILD_TESTING)
    add_subdirectory(tests)
  endif()
endif()
