# Install rules beyond the per-folder ones (kt_install_library, cli/): the CMake package
# (kinetag::core ... kinetag::retarget), the pkg-config file, and the runtime data.
# Both package files locate the prefix relative to themselves, so
# `cmake --install build --prefix DIR` gives a working package at any DIR.
include(CMakePackageConfigHelpers)

install(EXPORT kinetagTargets NAMESPACE kinetag:: DESTINATION ${KT_INSTALL_CMAKEDIR}
        FILE kinetagTargets.cmake)
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/kinetagConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/kinetagConfig.cmake
                              INSTALL_DESTINATION ${KT_INSTALL_CMAKEDIR}
                              PATH_VARS KT_INSTALL_INCLUDEDIR KT_INSTALL_DATADIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/kinetagConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/kinetagConfig.cmake ${PROJECT_BINARY_DIR}/kinetagConfigVersion.cmake
        DESTINATION ${KT_INSTALL_CMAKEDIR})

# pkg-config: prefix from ${pcfiledir}. Ceres has no .pc file, so its library and its
# folder are named directly; the other dependencies have .pc files (Requires.private).
file(RELATIVE_PATH KT_PC_PREFIX_FROM_PCDIR "/kt_prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/kt_prefix")
get_target_property(kt_ceres_location Ceres::ceres LOCATION)
get_filename_component(KT_PC_CERES_LIBDIR "${kt_ceres_location}" DIRECTORY)
configure_file(${CMAKE_CURRENT_LIST_DIR}/kinetag.pc.in ${PROJECT_BINARY_DIR}/kinetag.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/kinetag.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# Runtime data: the markersets kinetag ships, and the report viewer's assets where the
# branch has them.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/markersets DESTINATION ${KT_INSTALL_DATADIR}
        FILES_MATCHING PATTERN "*.json")
if(EXISTS ${PROJECT_SOURCE_DIR}/cli/report_assets)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/cli/report_assets DESTINATION ${KT_INSTALL_DATADIR})
endif()
