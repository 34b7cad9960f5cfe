# Every tests/test_<stage>*.cpp is its own Catch2 executable; each TEST_CASE
# becomes one CTest test. Test data lives in fixtures/ and tests/data/.
find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(mrid_catch_main OBJECT catch_main.cpp)
target_link_libraries(mrid_catch_main PUBLIC Catch2::Catch2)

file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${test_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE mrid_catch_main mrid_all)
  target_compile_definitions(${name} PRIVATE
    MRID_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MRID_BINARY="$<TARGET_FILE:mrid>")
  add_dependencies(${name} mrid)
  # A name CTest mangles (it splits at ";") would match no test case: fail
  # then instead of passing with "No tests ran".
  catch_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} EXTRA_ARGS --warn NoTests)
endforeach()
