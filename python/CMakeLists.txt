# The Python module: revreplay._core (pybind11, Debian's pybind11-dev) and the pure-Python
# package around it. The build tree holds an importable copy in build/python/revreplay, so
# PYTHONPATH=build/python works without installing; `cmake --install` puts the package in
# <prefix>/lib/python3.<minor>/dist-packages (on the path of Debian's python3 for /usr/local).
find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 REQUIRED CONFIG)

# NO_EXTRAS: no LTO (the core library is not LTO-compiled; it only adds a slow serial link).
# The module's files, one a topic (python/src/module.cpp says which); their includes name the
# room: "python/src/bindings.hpp" from the source root.
pybind11_add_module(revreplay_python MODULE NO_EXTRAS src/module.cpp src/trace.cpp src/run.cpp src/env.cpp)
target_include_directories(revreplay_python PRIVATE ${PROJECT_SOURCE_DIR})
set_target_properties(revreplay_python PROPERTIES OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/revreplay)
target_link_libraries(revreplay_python PRIVATE revreplay_core)

set(REVREPLAY_PY_FILES revreplay/__init__.py revreplay/_args.py revreplay/results.py revreplay/env.py
    revreplay/spaces.py revreplay/animation.py revreplay/plot.py revreplay/_core.pyi revreplay/py.typed)
foreach(f ${REVREPLAY_PY_FILES})
  configure_file(${f} ${CMAKE_BINARY_DIR}/python/${f} COPYONLY)
endforeach()

# revreplay/_version.py: the version without the compiled core (pip's metadata reads CMakeLists.txt).
file(WRITE ${CMAKE_BINARY_DIR}/python/revreplay/_version.py.tmp
     "# Written by CMake (python/CMakeLists.txt).\n__version__ = \"${PROJECT_VERSION}\"\ngit_revision = None\n")
configure_file(${CMAKE_BINARY_DIR}/python/revreplay/_version.py.tmp ${CMAKE_BINARY_DIR}/python/revreplay/_version.py COPYONLY)

set(REVREPLAY_PYTHON_INSTALL_DIR
    "lib/python3.${Python3_VERSION_MINOR}/dist-packages" CACHE STRING
    "where `cmake --install` puts the revreplay Python package (relative to the prefix)")
install(TARGETS revreplay_python LIBRARY DESTINATION ${REVREPLAY_PYTHON_INSTALL_DIR}/revreplay)
install(FILES ${REVREPLAY_PY_FILES} ${CMAKE_BINARY_DIR}/python/revreplay/_version.py
        DESTINATION ${REVREPLAY_PYTHON_INSTALL_DIR}/revreplay)
