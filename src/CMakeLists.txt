# One library with the whole simulator, one executable. Sources are picked up by folder so that
# each room of src/ (model, integrate, body, sim, experiment, io) stays self-contained.
file(GLOB_RECURSE REVREPLAY_LIB_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/model/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/integrate/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/body/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/experiment/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp)
file(GLOB REVREPLAY_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
list(FILTER REVREPLAY_CLI_SOURCES EXCLUDE REGEX ".*/main\\.cpp$")

configure_file(${CMAKE_CURRENT_SOURCE_DIR}/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/version.hpp @ONLY)

add_library(revreplay_core STATIC ${REVREPLAY_LIB_SOURCES} ${REVREPLAY_CLI_SOURCES})
target_compile_definitions(revreplay_core PRIVATE REVREPLAY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(revreplay_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(revreplay_core PUBLIC
  SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunlinsolspgmr
  SUNDIALS::sunnonlinsolfixedpoint SUNDIALS::sunnonlinsolnewton
  Eigen3::Eigen Boost::program_options PkgConfig::ODE Threads::Threads
  OpenSSL::Crypto nlohmann_json::nlohmann_json)

add_executable(revreplay cli/main.cpp)
target_link_libraries(revreplay PRIVATE revreplay_core)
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
