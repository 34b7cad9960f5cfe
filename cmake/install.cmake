# Install rules and the CMake package config, so a controller project can
#   find_package(mrid REQUIRED)                      # mrid::tables, mrid::damper and the stages below them
#   find_package(mrid REQUIRED COMPONENTS lookup)    # only mrid::lookup (header-only)
# and link mrid::lookup (TableSet, load_table_set, force/current lookups; needs
# nothing but nlohmann-json) or mrid::tables (the table builder and writers).
# Headers install under include/mrid/<stage>/, included as "tables/lookup.h".
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(MRID_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/mrid)
set(MRID_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/mrid)

# The dependency-light lookup: the header src/tables/lookup.h and nlohmann-json.
add_library(mrid_lookup INTERFACE)
target_include_directories(mrid_lookup INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
  $<INSTALL_INTERFACE:${MRID_INSTALL_INCLUDEDIR}>)
target_link_libraries(mrid_lookup INTERFACE nlohmann_json::nlohmann_json)
target_compile_features(mrid_lookup INTERFACE cxx_std_17)
set_target_properties(mrid_lookup PROPERTIES EXPORT_NAME lookup)
add_library(mrid::lookup ALIAS mrid_lookup)
install(TARGETS mrid_lookup EXPORT mridLookupTargets)
install(FILES ${PROJECT_SOURCE_DIR}/src/tables/lookup.h DESTINATION ${MRID_INSTALL_INCLUDEDIR}/tables)
install(EXPORT mridLookupTargets NAMESPACE mrid:: DESTINATION ${MRID_INSTALL_CMAKEDIR})

# mrid_tables and every stage it links (exported as mrid::core … mrid::tables).
set(MRID_EXPORTED_STAGES core io signal model fit tables damper)
foreach(stage IN LISTS MRID_EXPORTED_STAGES)
  set_target_properties(mrid_${stage} PROPERTIES EXPORT_NAME ${stage})
  # io/matio_api.h is mrid's own loader of matio, which needs matio's headers.
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/src/${stage}/ DESTINATION ${MRID_INSTALL_INCLUDEDIR}/${stage}
          FILES_MATCHING PATTERN "*.h" PATTERN "matio_api.h" EXCLUDE)
  list(APPEND MRID_EXPORTED_TARGETS mrid_${stage})
endforeach()
install(TARGETS ${MRID_EXPORTED_TARGETS} EXPORT mridTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(EXPORT mridTargets NAMESPACE mrid:: DESTINATION ${MRID_INSTALL_CMAKEDIR})
install(TARGETS mrid RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/mridConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/mridConfig.cmake
  INSTALL_DESTINATION ${MRID_INSTALL_CMAKEDIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/mridConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/mridConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/mridConfigVersion.cmake
        DESTINATION ${MRID_INSTALL_CMAKEDIR})
