# Every tests/test_<stage>*.cpp is its own Catch2 executable; each TEST_CASE
# becomes one CTest test. Test data lives in fixtures/ and tests/data/.
find_package(Catch2 2 REQUIRED)
include(Catch)

# Debian's Catch2 ships its main() compiled (libCatch2WithMain.a): compiling
# it here took 45 s of every build.

# One precompiled header for every test (cmake/pch.cmake). Not Ceres: glog
# defines CHECK too, and after Catch2's it would silently replace Catch2's
# CHECK; the tests that need Ceres #undef glog's CHECK before including
# Catch2, so they are built without the shared header.
set(mrid_test_pch_from "")
function(mrid_test_pch name src)
  # A test that includes Ceres says so by undefining glog's CHECK (read when
  # CMake configures: a new test file is found then; adding the line to an
  # existing one needs a re-configure, or its Catch2 CHECK fails to compile).
  file(STRINGS ${src} undefines_check REGEX "^#undef CHECK$")
  if(undefines_check)
    return()
  endif()
  if(mrid_test_pch_from STREQUAL "")
    mrid_pch_first(${name} <catch2/catch.hpp> <Eigen/Dense> <nlohmann/json.hpp>)
    set(mrid_test_pch_from ${name} PARENT_SCOPE)
  else()
    mrid_pch_reuse(${name} ${mrid_test_pch_from})
  endif()
endfunction()

file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${test_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE Catch2::Catch2WithMain mrid_all)
  mrid_test_pch(${name} ${src})
  target_compile_definitions(${name} PRIVATE
    MRID_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MRID_BINARY="$<TARGET_FILE:mrid>")
  add_dependencies(${name} mrid)
  # A name CTest mangles (it splits at ";") would match no test case: fail
  # then instead of passing with "No tests ran".
  catch_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} EXTRA_ARGS --warn NoTests)
endforeach()

# The C99 lookup, compiled as strict C99, against the C++ lookup.
target_link_libraries(test_tables_lookup_c PRIVATE mrid_lookup_c99)

# test_io_mat also writes and reads with matio directly, as the reference.
target_link_libraries(test_io_mat PRIVATE PkgConfig::MATIO)

# Scale tests (tests/scale/): the distributed re-fit recipes run for real —
# scripts/slurm-refit.sbatch on a throw-away one-node Slurm cluster
# (scripts/slurm-local) and scripts/parallel-refit with GNU parallel — each
# checked against a local `mrid batch` of the same archive. Label "scale":
# scripts/test-sanitized leaves them out (-LE scale), as they test the
# orchestration, not mrid's memory safety. RUN_SERIAL: each wants both cores.
# Every step in them has its own deadline well inside TIMEOUT, so they stop
# their daemons and remove their folders even when they fail.
foreach(scale_test slurm_refit parallel_refit)
  add_test(NAME scale_${scale_test}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scale/${scale_test}.sh $<TARGET_FILE:mrid> ${PROJECT_SOURCE_DIR})
  set_tests_properties(scale_${scale_test} PROPERTIES LABELS scale RUN_SERIAL TRUE TIMEOUT 600)
endforeach()

# The Python module (python/), built and installed into a virtual environment
# the way its users install it, then its pytest tests (tests/python/) against
# this build's mrid. Not in the sanitized pass: the module is loaded by the
# Python interpreter, which is not built with the sanitizers. RUN_SERIAL: the
# module's own CMake build (first run: every stage) wants both cores.
if(NOT MRID_SANITIZE AND EXISTS /usr/bin/python3)
  add_test(NAME python_module
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python/run_pytest.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}
                   $<TARGET_FILE:mrid>)
  set(mrid_python_cmake_args "")
  if(CMAKE_CXX_COMPILER_LAUNCHER)
    set(mrid_python_cmake_args "-DCMAKE_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}")
  endif()
  set_tests_properties(python_module PROPERTIES LABELS python RUN_SERIAL TRUE TIMEOUT 1800
                       ENVIRONMENT "CMAKE_ARGS=${mrid_python_cmake_args}")
endif()
