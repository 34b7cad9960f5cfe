# One static library per pipeline stage; each links only the stages above it,
# so the dependency direction (core → io → signal → model → fit → tables → report → batch)
# is enforced by the build, not by convention.
set(mrid_fmt_include $<TARGET_PROPERTY:fmt::fmt-header-only,INTERFACE_INCLUDE_DIRECTORIES>)

function(mrid_stage name)
  cmake_parse_arguments(S "" "" "DEPS" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  if(NOT sources)  # a stage still being written
    add_library(mrid_${name} INTERFACE)
    target_link_libraries(mrid_${name} INTERFACE ${S_DEPS})
    return()
  endif()
  add_library(mrid_${name} STATIC ${sources})
  target_include_directories(mrid_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
    $<INSTALL_INTERFACE:include/mrid>)
  target_compile_options(mrid_${name} PRIVATE -Wall -Wextra)
  # fmt's headers only (core/format.h defines FMT_HEADER_ONLY): nothing to
  # link, and nothing for projects using the installed mrid to find.
  target_include_directories(mrid_${name} SYSTEM PRIVATE ${mrid_fmt_include})
  set_target_properties(mrid_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(mrid_${name} PUBLIC ${S_DEPS})
  if(MRID_SANITIZE)  # instrumented objects need the sanitizer runtimes wherever they are linked
    target_link_options(mrid_${name} INTERFACE -fsanitize=address,undefined)
    # and code that shares Eigen objects with them must be compiled alike:
    # under ASan Eigen allocates with its own aligned malloc, without it with
    # malloc, and a matrix made on one side and freed on the other is then
    # freed by the wrong one (the installed package's consumers).
    target_compile_options(mrid_${name} INTERFACE -fsanitize=address)
  endif()
endfunction()

mrid_stage(core DEPS Eigen3::Eigen Threads::Threads)
mrid_stage(io DEPS mrid_core ${CMAKE_DL_LIBS} nlohmann_json::nlohmann_json ZLIB::ZLIB)
# toml++ header-only (its default), in the two files that parse TOML, rather
# than its shared library: one C++ shared library fewer to load at every
# start, and with none left libstdc++ can be linked statically.
set(mrid_toml_include $<TARGET_PROPERTY:tomlplusplus::tomlplusplus,INTERFACE_INCLUDE_DIRECTORIES>)
target_include_directories(mrid_io SYSTEM PRIVATE ${mrid_toml_include})
# matio's and HDF5's headers only: io/matio_api.cpp loads the library itself.
target_include_directories(mrid_io SYSTEM PRIVATE ${MATIO_INCLUDE_DIRS})
set_source_files_properties(io/matio_api.cpp PROPERTIES
                            COMPILE_DEFINITIONS MRID_MATIO_SONAME="${MRID_MATIO_SONAME}")
mrid_stage(signal DEPS mrid_io)
mrid_stage(model DEPS mrid_core ${MRID_SUNDIALS_LIBRARIES})
mrid_stage(fit DEPS mrid_signal mrid_model Ceres::ceres nlohmann_json::nlohmann_json)
mrid_stage(tables DEPS mrid_fit mrid_io)
mrid_stage(report DEPS mrid_tables)
# The controller files `mrid tables` writes beside the tables, compiled in as
# they are in src/tables/c/ (a change there re-runs CMake).
set(mrid_controller_files ${CMAKE_CURRENT_SOURCE_DIR}/tables/c/mrid_lookup.h
                          ${CMAKE_CURRENT_SOURCE_DIR}/tables/c/mrid_lookup.m)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${mrid_controller_files})
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/tables/c/mrid_lookup.h MRID_LOOKUP_H_TEXT)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/tables/c/mrid_lookup.m MRID_LOOKUP_M_TEXT)
configure_file(tables/controller_files.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/controller_files.cpp @ONLY)
target_sources(mrid_tables PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated/controller_files.cpp)
# The C99 lookup compiled as the strictest C99 (every warning an error), on
# tables of doubles: what the tests compare with the C++ lookup and
# bench_lookup times.
add_library(mrid_lookup_c99 STATIC tables/c/mrid_lookup_double.c)
set_target_properties(mrid_lookup_c99 PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(mrid_lookup_c99 PRIVATE -Wall -Wextra -Werror -pedantic)
target_include_directories(mrid_lookup_c99 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tables/c)
mrid_stage(batch DEPS mrid_report)
# The identified damper as a component (Damper, and its C interface).
mrid_stage(damper DEPS mrid_fit)
target_include_directories(mrid_batch SYSTEM PRIVATE ${mrid_toml_include})
# Synthetic campaigns with known truth (`mrid synth`, the fixtures): a side
# branch that writes what io/ reads.
mrid_stage(synthetic DEPS mrid_io mrid_model)
# The closed loop (`mrid loop`): the identified Damper as the plant of a
# seat, the tables in its controllers, and a report page.
mrid_stage(loop DEPS mrid_damper mrid_report)
target_include_directories(mrid_loop SYSTEM PRIVATE ${mrid_toml_include})

add_library(mrid_all INTERFACE)
target_link_libraries(mrid_all INTERFACE mrid_batch mrid_synthetic mrid_damper mrid_loop)

file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(mrid ${cli_sources})
target_link_libraries(mrid PRIVATE mrid_all CLI11::CLI11)
target_compile_definitions(mrid PRIVATE MRID_VERSION="${PROJECT_VERSION}")
target_compile_options(mrid PRIVATE -Wall -Wextra)
target_include_directories(mrid SYSTEM PRIVATE ${mrid_fmt_include})

# Flag groups among the stages (cmake/pch.cmake): without Ceres's
# definitions, and with them.
mrid_pch_first(mrid_core <Eigen/Dense>)
mrid_pch_reuse(mrid_model mrid_core)
mrid_pch_first(mrid_io <Eigen/Dense> <nlohmann/json.hpp>)
mrid_pch_reuse(mrid_signal mrid_io)
mrid_pch_reuse(mrid_synthetic mrid_io)
mrid_pch_first(mrid_fit <Eigen/Dense> <ceres/ceres.h> <nlohmann/json.hpp>)
mrid_pch_reuse(mrid_tables mrid_fit)
mrid_pch_reuse(mrid_report mrid_fit)
mrid_pch_reuse(mrid_batch mrid_fit)
mrid_pch_reuse(mrid_damper mrid_fit)
mrid_pch_reuse(mrid_loop mrid_fit)
mrid_pch_first(mrid <CLI/CLI.hpp> <Eigen/Dense> <nlohmann/json.hpp>)
