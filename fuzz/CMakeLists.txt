# libFuzzer targets for the loaders (configure with clang++ and -DMRID_FUZZ=ON).
# The io and core sources are compiled again here with coverage instrumentation
# and ASan/UBSan, so the normal libraries (and everything that links them) are
# unaffected. Run them with scripts/fuzz.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "MRID_FUZZ needs clang++ (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

set(mrid_fuzz_flags -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                    -fno-omit-frame-pointer -g)
file(GLOB mrid_fuzz_sources CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/../src/core/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/../src/io/*.cpp)
add_library(mrid_io_fuzz STATIC ${mrid_fuzz_sources})
target_include_directories(mrid_io_fuzz PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../src)
target_compile_options(mrid_io_fuzz PRIVATE ${mrid_fuzz_flags})
target_include_directories(mrid_io_fuzz SYSTEM PRIVATE ${MATIO_INCLUDE_DIRS})
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/../src/io/matio_api.cpp PROPERTIES
                            COMPILE_DEFINITIONS MRID_MATIO_SONAME="${MRID_MATIO_SONAME}")
target_link_libraries(mrid_io_fuzz PUBLIC Eigen3::Eigen Threads::Threads ${CMAKE_DL_LIBS}
                      nlohmann_json::nlohmann_json ZLIB::ZLIB)
# toml++ header-only, as mrid_io compiles it (src/CMakeLists.txt), not
# Debian's libtomlplusplus.so that tomlplusplus::tomlplusplus links (with
# -DTOML_HEADER_ONLY=0): the fuzzed parser is the one mrid runs, and no
# g++-built C++ library's frames are unwound by the fuzz binary's runtime.
target_include_directories(mrid_io_fuzz SYSTEM PRIVATE
                           $<TARGET_PROPERTY:tomlplusplus::tomlplusplus,INTERFACE_INCLUDE_DIRECTORIES>)

function(mrid_fuzz_target target source)
  add_executable(${target} ${source})
  target_compile_options(${target} PRIVATE ${mrid_fuzz_flags})
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${target} PRIVATE mrid_io_fuzz)
endfunction()

foreach(target fuzz_csv fuzz_mat fuzz_manifest fuzz_init)
  mrid_fuzz_target(${target} ${target}.cpp)
endforeach()
mrid_fuzz_target(fuzz_mat_in_process fuzz_mat.cpp)
target_compile_definitions(fuzz_mat_in_process PRIVATE MRID_FUZZ_MAT_IN_PROCESS)
