find_package(GTest REQUIRED)
include(GoogleTest)

# Unit tests mirror src/ (tests/unit/<room>_*.cpp); integration tests drive the revreplay binary.
file(GLOB REVREPLAY_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(revreplay_unit_tests ${REVREPLAY_UNIT_TESTS})
target_link_libraries(revreplay_unit_tests PRIVATE revreplay_core GTest::gtest_main)
target_compile_definitions(revreplay_unit_tests PRIVATE
  REVREPLAY_SOURCE_DIR="${PROJECT_SOURCE_DIR}" REVREPLAY_BINARY="$<TARGET_FILE:revreplay>")
add_dependencies(revreplay_unit_tests revreplay)
gtest_discover_tests(revreplay_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)

if(REVREPLAY_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB REVREPLAY_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  if(REVREPLAY_BENCH_SOURCES)
    add_executable(revreplay_bench ${REVREPLAY_BENCH_SOURCES})
    target_link_libraries(revreplay_bench PRIVATE revreplay_core benchmark::benchmark_main)
    target_compile_definitions(revreplay_bench PRIVATE REVREPLAY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
endif()

# Every shipped .ini parses with Python's configparser.
add_test(NAME Configs.ParseWithPythonConfigparser COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/configs_parse.py
         ${PROJECT_SOURCE_DIR})

# The generated sweep files are what experiments/make_studies.py writes; experiments/science.py's
# statistics and its reading of a real sweep directory.
add_test(NAME Configs.GeneratedStudiesAreCurrent COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/experiments/make_studies.py --check)
add_test(NAME Python.ScienceStatistics COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/science_test.py
         $<TARGET_FILE:revreplay> ${PROJECT_SOURCE_DIR})
# experiments/radius.py (larger arenas, issue 24): the trend test on known data, the section from real sweeps.
add_test(NAME Python.RadiusSection COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/radius_test.py
         $<TARGET_FILE:revreplay> ${PROJECT_SOURCE_DIR})
# scripts/numpy_ratio.py (issue 25's ratio to the numpy port): both run, the ratio, hostile files refused.
add_test(NAME Python.NumpyRatio COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/numpy_ratio_test.py
         $<TARGET_FILE:revreplay> ${PROJECT_SOURCE_DIR})
# experiments/disruption.py (the replay-disruption section): its statistics and a tiny real sweep.
add_test(NAME Python.DisruptionSection COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/disruption_test.py
         $<TARGET_FILE:revreplay> ${PROJECT_SOURCE_DIR})

# trace --format hdf5: trace.h5 holds the CSVs' numbers to the bit (h5py + numpy).
add_test(NAME Python.TraceHdf5EqualsCsv COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/trace_hdf5_test.py
         $<TARGET_FILE:revreplay> ${PROJECT_SOURCE_DIR})
set_tests_properties(Python.TraceHdf5EqualsCsv PROPERTIES TIMEOUT 300)

# Install from a copy of the source, delete the copy, run everything from the prefix; the
# native build's results equal this (portable) build's. Minutes: a build of its own.
add_test(NAME Install.FromACopyWithTheSourceRemoved
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/install_test.sh ${PROJECT_SOURCE_DIR} $<TARGET_FILE:revreplay>)
set_tests_properties(Install.FromACopyWithTheSourceRemoved PROPERTIES TIMEOUT 1500 LABELS install)

# One version everywhere (binary, manifest, CHANGELOG, CITATION.cff, release tag).
add_test(NAME Release.VersionAgreesEverywhere
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/release/version_test.sh ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE:revreplay> ${PROJECT_VERSION})

# revreplay animate on a real run --record-activity: frame counts (ffprobe), the replay mark in
# exactly the replay window, raster, bad input -> exit 2 (tests/python/animate_test.py).
add_test(NAME Python.AnimateReplay COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/animate_test.py
         $<TARGET_FILE:revreplay> ${PROJECT_SOURCE_DIR})
set_tests_properties(Python.AnimateReplay PROPERTIES TIMEOUT 300)

# The Python module against the command line (bit-identical numbers, errors, MazeEnv, Ctrl-C).
if(TARGET revreplay_python)
  add_test(NAME Python.ModuleEqualsCli
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/module_test.py $<TARGET_FILE:revreplay> ${PROJECT_SOURCE_DIR})
  set_tests_properties(Python.ModuleEqualsCli PROPERTIES ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python" TIMEOUT 600)
  # Python is as strict as the command line (issue 21): types, ranges, unknown keywords, keys
  # given twice; and no number depends on the process's locale (needs de_DE.UTF-8: setup.sh).
  add_test(NAME Python.ArgumentsAsStrictAsTheCli COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/arguments_test.py)
  add_test(NAME Python.LocaleIndependence COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/locale_test.py)
  # revreplay.results: summary.csv's numbers to the bit, stuck from the flag, conditions matched by
  # meaning, each trial's goal, and no report script with definitions of its own.
  add_test(NAME Python.ResultsOneDefinition COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/results_test.py
           $<TARGET_FILE:revreplay> ${PROJECT_SOURCE_DIR})
  set_tests_properties(Python.ArgumentsAsStrictAsTheCli Python.LocaleIndependence Python.ResultsOneDefinition PROPERTIES
                       ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python" TIMEOUT 600)
  add_test(NAME Python.ExampleRuns
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/examples/replay_vs_no_replay.py --experiments 8 --trials 20 --best-case --out ${CMAKE_CURRENT_BINARY_DIR}/example_out)
  set_tests_properties(Python.ExampleRuns PROPERTIES ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;MPLBACKEND=Agg" TIMEOUT 600)
  # Issue 26: MazeEnv against the Gymnasium API's rules, without gymnasium and with a stand-in
  # package; progress, provenance, recordings, self-describing outputs, pictures; the stubs;
  # pip install and pip wheel offline in a venv.
  add_test(NAME Python.GymnasiumConformance COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/gymnasium_test.py)
  add_test(NAME Python.NotebookUse
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/notebook_test.py $<TARGET_FILE:revreplay> ${PROJECT_SOURCE_DIR})
  add_test(NAME Python.StubsMatchTheModule COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/stubs_test.py)
  # Issue 24: the module at other network sizes (place.grid_n, action.count): arrays, run, MazeEnv.
  add_test(NAME Python.OtherNetworkSizes COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/sizes_test.py)
  set_tests_properties(Python.GymnasiumConformance Python.NotebookUse Python.StubsMatchTheModule Python.OtherNetworkSizes PROPERTIES
                       ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;MPLBACKEND=Agg" TIMEOUT 600)
  add_test(NAME Python.PipInstallInAVenv
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python/pip_install_test.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  set_tests_properties(Python.PipInstallInAVenv PROPERTIES TIMEOUT 600)
endif()

# Every #include "room/..." in src/ and python/src/ is allowed by the table in
# docs/architecture.md (who may include whom); violations are named file:line.
add_test(NAME Layering.IncludesFollowTheRooms
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/release/layering_test.sh ${PROJECT_SOURCE_DIR})

# The ROS link against real ROS (tests/ros/ros_test.py, docs/ros.md): each case starts a private
# roscore on a free loopback port and stops everything it started. Registered only in a build with
# ROS and with roscore, rostopic, rosbag and rospy installed (scripts/setup.sh installs them).
if(REVREPLAY_HAVE_ROS)
  find_program(REVREPLAY_ROSCORE roscore)
  find_program(REVREPLAY_ROSTOPIC rostopic)
  find_program(REVREPLAY_ROSBAG rosbag)
  find_program(REVREPLAY_ROSLAUNCH roslaunch)
  execute_process(COMMAND /usr/bin/python3 -c "import rospy, rosbag, geometry_msgs.msg, sensor_msgs.msg"
                  RESULT_VARIABLE _rospy_missing OUTPUT_QUIET ERROR_QUIET)
  if(REVREPLAY_ROSCORE AND REVREPLAY_ROSTOPIC AND REVREPLAY_ROSBAG AND REVREPLAY_ROSLAUNCH AND _rospy_missing EQUAL 0)
    foreach(case identity realtime lost wrongtype bag rospy topics)
      add_test(NAME ROS.${case} COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/ros/ros_test.py ${case}
               $<TARGET_FILE:revreplay> ${PROJECT_SOURCE_DIR})
      set_tests_properties(ROS.${case} PROPERTIES TIMEOUT 240 LABELS ros)
    endforeach()
  else()
    message(STATUS "ROS tests: not registered (roscore, rostopic, rosbag, roslaunch or python3-rospy missing)")
  endif()
endif()
