# Ceres's dependencies (glog, gflags, SuiteSparse, CXSparse, LAPACK/BLAS) and
# SUNDIALS (and zlib) linked from Debian's static archives instead of their shared
# libraries. Every mrid command loads its shared libraries at start, before
# doing anything: with these ~20 of them that was 5 of the ~5.5 ms
# `mrid --version` took, the largest part of a quick command such as
# `mrid tables` (~24 ms). Archives that are not position-independent
# (libunwind.a) and libraries Debian ships only shared (METIS) stay shared.
# Included after find_package(Ceres) and SUNDIALS.
# The option itself is declared in CMakeLists.txt, before find_package(Ceres).
set(MRID_SUNDIALS_LIBRARIES SUNDIALS::cvodes SUNDIALS::nvecserial)
if(NOT MRID_STATIC_DEPS)
  return()
endif()

# /usr/lib/.../libX.so[.N…] → /usr/lib/.../libX.a when that exists.
function(mrid_static_path out path)
  set(${out} "${path}" PARENT_SCOPE)
  # (Two ifs: ${CMAKE_MATCH_1} in the same if() would be expanded before the match.)
  if(path MATCHES "^(.*/lib[^/]+)\\.so(\\.[0-9.]+)?$")
    if(EXISTS "${CMAKE_MATCH_1}.a")
      set(${out} "${CMAKE_MATCH_1}.a" PARENT_SCOPE)
    endif()
  endif()
endfunction()

# The target's own library, and the libraries it names by path.
function(mrid_use_static_archive target)
  if(NOT TARGET ${target})
    return()
  endif()
  foreach(property IMPORTED_LOCATION IMPORTED_LOCATION_RELEASE IMPORTED_LOCATION_NONE)
    get_target_property(location ${target} ${property})
    if(location)
      mrid_static_path(static "${location}")
      set_target_properties(${target} PROPERTIES ${property} "${static}")
    endif()
  endforeach()
  get_target_property(links ${target} INTERFACE_LINK_LIBRARIES)
  if(links)
    set(static_links "")
    foreach(item IN LISTS links)
      mrid_static_path(item "${item}")
      list(APPEND static_links "${item}")
    endforeach()
    set_target_properties(${target} PROPERTIES INTERFACE_LINK_LIBRARIES "${static_links}")
  endif()
endfunction()

foreach(target glog::glog SuiteSparse::CHOLMOD SuiteSparse::SPQR SuiteSparse::AMD SuiteSparse::CAMD
               SuiteSparse::COLAMD SuiteSparse::CCOLAMD SuiteSparse::Config CXSparse::CXSparse
               BLAS::BLAS LAPACK::LAPACK Ceres::ceres ZLIB::ZLIB)
  mrid_use_static_archive(${target})
endforeach()
# CHOLMOD's archive calls METIS, which its shared library linked itself
# (libmetis5 has no libmetis.so without libmetis-dev: found by its SONAME).
find_library(MRID_METIS_LIBRARY NAMES metis libmetis.so.5 REQUIRED)
set_property(TARGET SuiteSparse::CHOLMOD APPEND PROPERTY INTERFACE_LINK_LIBRARIES ${MRID_METIS_LIBRARY})
# glog's archive needs what its shared library brought: libunwind. It also
# defines the _Unwind_* functions C++ exceptions go through; libgcc_s goes
# first, so that exceptions keep gcc's unwinder, as with the shared glog.
set_property(TARGET glog::glog APPEND PROPERTY INTERFACE_LINK_LIBRARIES gcc_s unwind)

# LAPACK's and BLAS's archives are Fortran (libgfortran, which uses
# libquadmath); SuiteSparse's use OpenMP (libgomp). libgfortran's and
# libgomp's archives come with GCC (libgfortran-12-dev, libgcc-12-dev),
# which mrid's packages always bring (libsundials-dev depends on gfortran),
# and the GCC Runtime Library Exception covers linking them in: two shared
# objects fewer at every start. libquadmath stays shared: it is LGPL-2.1,
# outside that exception. Where the compiler has no archive, a runtime stays
# shared. They follow Ceres's own dependencies, which name LAPACK's and
# SuiteSparse's archives by path (not through their targets), so on
# Ceres's link interface, after them.
foreach(runtime gfortran gomp)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=lib${runtime}.a
                  OUTPUT_VARIABLE archive OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(IS_ABSOLUTE "${archive}" AND EXISTS "${archive}")
    set_property(TARGET Ceres::ceres APPEND PROPERTY INTERFACE_LINK_LIBRARIES "${archive}")
  else()
    set_property(TARGET Ceres::ceres APPEND PROPERTY INTERFACE_LINK_LIBRARIES ${runtime})
  endif()
endforeach()
set_property(TARGET Ceres::ceres APPEND PROPERTY INTERFACE_LINK_LIBRARIES quadmath)

# SUNDIALS ships its archives as targets of their own.
if(TARGET SUNDIALS::cvodes_static AND TARGET SUNDIALS::nvecserial_static)
  set(MRID_SUNDIALS_LIBRARIES SUNDIALS::cvodes_static SUNDIALS::nvecserial_static)
endif()
