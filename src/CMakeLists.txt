# Two libraries and one executable. revreplay_core is the simulator (common, model, integrate,
# body, sim, experiment, io), installed and exported as revreplay::core; revreplay_cli holds the
# commands of the `revreplay` executable and is not part of the installed library. Sources are
# picked up by folder so that each room of src/ stays self-contained.
include(GNUInstallDirs)
file(GLOB_RECURSE REVREPLAY_LIB_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/common/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/model/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/integrate/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/body/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/experiment/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp)
file(GLOB REVREPLAY_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
list(FILTER REVREPLAY_CLI_SOURCES EXCLUDE REGEX ".*/main\\.cpp$")

# generated/version.hpp: the project version and the git revision recorded in every manifest,
# refreshed on every build (cmake/version_header.cmake), not only at configure time.
set(REVREPLAY_VERSION_ARGS -DSRC=${PROJECT_SOURCE_DIR} -DIN=${CMAKE_CURRENT_SOURCE_DIR}/version.hpp.in
    -DOUT=${CMAKE_CURRENT_BINARY_DIR}/generated/version.hpp -DPROJECT_VERSION=${PROJECT_VERSION})
execute_process(COMMAND ${CMAKE_COMMAND} ${REVREPLAY_VERSION_ARGS} -P ${PROJECT_SOURCE_DIR}/cmake/version_header.cmake)
add_custom_target(revreplay_version ALL
  COMMAND ${CMAKE_COMMAND} ${REVREPLAY_VERSION_ARGS} -P ${PROJECT_SOURCE_DIR}/cmake/version_header.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/generated/version.hpp
  COMMENT "git revision for manifests")

add_library(revreplay_core STATIC ${REVREPLAY_LIB_SOURCES})
add_library(revreplay::core ALIAS revreplay_core)
add_dependencies(revreplay_core revreplay_version)
# PIC so that the Python module (a shared object) can link the same library.
set_target_properties(revreplay_core PROPERTIES EXPORT_NAME core OUTPUT_NAME revreplay POSITION_INDEPENDENT_CODE ON)
target_include_directories(revreplay_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/revreplay>)
target_link_libraries(revreplay_core PUBLIC
  SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunlinsolspgmr
  SUNDIALS::sunnonlinsolfixedpoint SUNDIALS::sunnonlinsolnewton
  Eigen3::Eigen Boost::program_options PkgConfig::ODE Threads::Threads
  OpenSSL::Crypto nlohmann_json::nlohmann_json hdf5::hdf5)

add_library(revreplay_cli STATIC ${REVREPLAY_CLI_SOURCES})
set_target_properties(revreplay_cli PROPERTIES POSITION_INDEPENDENT_CODE ON)
# The source tree is the last place the CLI looks for its data files (cli/common.hpp data_file).
target_compile_definitions(revreplay_cli PRIVATE REVREPLAY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(revreplay_cli PUBLIC revreplay_core)

add_executable(revreplay cli/main.cpp)
target_link_libraries(revreplay PRIVATE revreplay_cli)
set_target_properties(revreplay PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# The presets in models/ are embedded in the binary, so `--preset paper` works from anywhere.
file(GLOB REVREPLAY_PRESETS ${PROJECT_SOURCE_DIR}/models/*.ini)
set(REVREPLAY_PRESET_ENTRIES "")
foreach(f ${REVREPLAY_PRESETS})
  get_filename_component(n ${f} NAME_WE)
  file(READ ${f} txt)
  string(APPEND REVREPLAY_PRESET_ENTRIES "    {\"${n}\", R\"revreplay_ini(${txt})revreplay_ini\"},\n")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${f})
endforeach()
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/io/presets_embedded.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/io/presets_embedded.hpp @ONLY)

# Install: the executable, the library with its headers and CMake package, and the data.
install(TARGETS revreplay RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS revreplay_core EXPORT revreplayTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/revreplay
        FILES_MATCHING PATTERN "*.hpp" PATTERN "cli" EXCLUDE PATTERN "ros" EXCLUDE)
install(DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/generated/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/revreplay
        FILES_MATCHING PATTERN "*.hpp")

# The ros room (src/ros/, docs/ros.md): ros-robot, ros-run and trace --bag, when cmake/ros.cmake
# found ROS. It stands above cli (its commands reuse cli's options and outputs), and cli's
# trace --bag calls its bag reader, so the two static libraries name each other.
if(REVREPLAY_HAVE_ROS)
  file(GLOB REVREPLAY_ROS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ros/*.cpp)
  add_library(revreplay_ros STATIC ${REVREPLAY_ROS_SOURCES})
  # ROS 1's generated message headers use std::allocator<void>::rebind, which C++20 removed.
  set_target_properties(revreplay_ros PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_STANDARD 17)
  target_link_libraries(revreplay_ros PUBLIC revreplay_cli revreplay_ros_deps)
  target_link_libraries(revreplay_cli PUBLIC revreplay_ros)
  target_compile_definitions(revreplay_cli PUBLIC REVREPLAY_HAVE_ROS)
endif()
