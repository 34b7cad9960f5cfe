cmake_minimum_required(VERSION 3.25)
project(mrid VERSION 0.1.0 LANGUAGES CXX C)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MRID_BUILD_TESTS "Build the Catch2 test suite" ON)
option(MRID_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(MRID_BUILD_PYTHON "Build the Python module (python/; setup.py turns it on)" OFF)

# Link only the shared libraries a binary really uses: matio's HDF5 drags in
# curl, gnutls, krb5 and ldap, whose loading cost ~25 ms at every start.
add_link_options(-Wl,--as-needed)
# No RPATH: every library mrid links is a system library the dynamic loader
# finds in its default paths. matio's pkg-config names HDF5's
# .../hdf5/serial/lib, which CMake put in the build tree's RUNPATH together
# with an empty entry; an empty entry means the current directory, so mrid
# looked for libglog.so.1 & co. in whatever folder it ran in (336 failed
# opens at start, and a library planted in a data folder would have been
# loaded).
set(CMAKE_SKIP_RPATH ON)
option(MRID_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MRID_FUZZ "Build libFuzzer targets (needs clang)" OFF)

if(MRID_SANITIZE)
  # UBSan without four of its checks, which were a third of the sanitized
  # build's time (fit/residual.cpp at -O1: 100 s with all, 66 s without):
  # null (a null dereference still stops the test, with ASan's SEGV report
  # and stack), vptr (type confusion through a virtual call; ASan still
  # catches the use-after-free that usually causes one), alignment (x86
  # and Eigen's aligned allocations) and pointer-overflow.
  set(mrid_ubsan_off vptr,null,alignment,pointer-overflow)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=${mrid_ubsan_off}
                      -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined -fno-sanitize=${mrid_ubsan_off})
endif()
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  # GCC 12 at -O3 warns about std::string's own memcpy in "literal" +
  # std::string (GCC bug 105651, fixed in 13): false positives only.
  add_compile_options(-Wno-stringop-overflow -Wno-stringop-overread -Wno-array-bounds)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# gflags from its static archive (cmake/static_deps.cmake); read by gflags's
# package config, which Ceres's loads.
option(MRID_STATIC_DEPS "Link Ceres's dependencies and SUNDIALS from static archives (faster start)" ON)
if(MRID_STATIC_DEPS)
  set(GFLAGS_SHARED FALSE)
endif()
find_package(Ceres REQUIRED)
find_package(SUNDIALS REQUIRED COMPONENTS cvodes nvecserial)
# MAT v7 files' compressed variables (io/mat_v5.cpp).
find_package(ZLIB REQUIRED)
include(cmake/static_deps.cmake)
if(MRID_STATIC_DEPS AND NOT MRID_SANITIZE AND NOT MRID_FUZZ)
  # libstdc++ and libgcc's unwinder from their archives too: the dynamic
  # loader bound ~1 800 of libstdc++'s symbols at every start (1.2 ms of
  # `mrid --version`'s 6.6). No other C++ shared library is linked (toml++ is
  # compiled in, below), so there is one libstdc++. The sanitizers, and the
  # fuzz targets (sanitized too), need theirs shared: an exception thrown in a
  # shared C++ library is otherwise raised by the binary's own unwinder into
  # frames whose personality routine is libgcc_s's, which aborts.
  add_link_options($<$<LINK_LANGUAGE:CXX>:-static-libstdc++> $<$<LINK_LANGUAGE:CXX>:-static-libgcc>)
endif()
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
# Header-only, in core/number_text.cpp alone (Dragonbox's shortest digits).
find_package(fmt 9 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
# mrid loads matio with dlopen on first use (src/io/matio_api.h): its name
# for dlopen is the shared library's SONAME, read off the library found here.
find_library(MRID_MATIO_LIBRARY NAMES matio HINTS ${MATIO_LIBRARY_DIRS} REQUIRED)
execute_process(COMMAND ${CMAKE_OBJDUMP} -p ${MRID_MATIO_LIBRARY} OUTPUT_VARIABLE mrid_matio_dynamic
                RESULT_VARIABLE mrid_objdump_status)
string(REGEX MATCH "SONAME +([^ \n]+)" mrid_matio_soname_line "${mrid_matio_dynamic}")
set(MRID_MATIO_SONAME "${CMAKE_MATCH_1}")
if(NOT mrid_objdump_status EQUAL 0 OR NOT MRID_MATIO_SONAME)
  message(FATAL_ERROR "cannot read the SONAME of ${MRID_MATIO_LIBRARY} with ${CMAKE_OBJDUMP} -p")
endif()

include(cmake/pch.cmake)
add_subdirectory(src)
add_subdirectory(tools)

if(MRID_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MRID_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(MRID_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# Install rules and the CMake package config (find_package(mrid)) for controller projects.
include(cmake/install.cmake OPTIONAL)

if(MRID_FUZZ)
  add_subdirectory(fuzz)
endif()
