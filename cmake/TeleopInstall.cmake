# What `cmake --install` puts where (GNU standard places), the exported package
# (find_package(teleop): teleop::core, teleop::dds, ...), the pkg-config files and CPack's .deb
# packages. Included at the end of the top-level CMakeLists.txt, once every target exists.
# docs/install.md describes the result; tests/install/ checks it.
include(CMakePackageConfigHelpers)

set(TELEOP_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/teleop)
set(TELEOP_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/teleop)  # tools/install_dirs.hpp reads it
set(TELEOP_INSTALL_PLUGINDIR ${CMAKE_INSTALL_LIBDIR}/teleop)
set(TELEOP_INSTALL_DOCDIR ${CMAKE_INSTALL_DATAROOTDIR}/doc/teleop)

# Libraries meant for users, by exported name. The others are in the export set because the
# static libraries name them in their link interface (rt, link, recording, sim_params,
# dds_settings, msgs, and warnings: empty once installed).
set(teleop_exported
    teleop_warnings:warnings teleop_core:core teleop_rt:rt teleop_link:link
    teleop_recording:recording teleop_sim_params:sim_params teleop_dds_settings:dds_settings
    teleop_config:config teleop_sim:sim teleop_device:device teleop_device_plugin:device_plugin)
if(TELEOP_BUILD_DDS)
  list(APPEND teleop_exported teleop_msgs:msgs teleop_dds:dds)
  # The generated headers include each other by bare name (idl/CMakeLists.txt).
  target_include_directories(teleop_msgs SYSTEM PUBLIC
                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/teleop_msgs/msg>)
endif()
set(teleop_export_targets)
foreach(entry ${teleop_exported})
  string(REPLACE ":" ";" pair ${entry})
  list(GET pair 0 target)
  list(GET pair 1 name)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  add_library(teleop::${name} ALIAS ${target})  # The same names inside this build.
  list(APPEND teleop_export_targets ${target})
endforeach()

install(TARGETS ${teleop_export_targets} EXPORT teleopTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
foreach(dir core rt link recording config_loader sim device dds)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
          COMPONENT dev)
endforeach()
if(TELEOP_BUILD_DDS)
  install(DIRECTORY ${PROJECT_BINARY_DIR}/idl/generated/teleop_msgs/msg/
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/teleop_msgs/msg COMPONENT dev
          FILES_MATCHING PATTERN "*.h")
endif()
install(EXPORT teleopTargets NAMESPACE teleop:: DESTINATION ${TELEOP_INSTALL_CMAKEDIR}
        COMPONENT dev)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/teleopConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/cmake/teleopConfig.cmake
                              INSTALL_DESTINATION ${TELEOP_INSTALL_CMAKEDIR})
# 0.x: a minor version may change the interface.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmake/teleopConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cmake/teleopConfig.cmake
              ${PROJECT_BINARY_DIR}/cmake/teleopConfigVersion.cmake
        DESTINATION ${TELEOP_INSTALL_CMAKEDIR} COMPONENT dev)

# pkg-config: relocatable (prefix from the .pc file's own folder).
file(RELATIVE_PATH teleop_pc_to_prefix ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig
     ${CMAKE_INSTALL_PREFIX})
string(REGEX REPLACE "/$" "" teleop_pc_to_prefix "${teleop_pc_to_prefix}")
foreach(pc teleop-core teleop-device-plugin)
  configure_file(${PROJECT_SOURCE_DIR}/cmake/${pc}.pc.in ${PROJECT_BINARY_DIR}/cmake/${pc}.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/cmake/${pc}.pc
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig COMPONENT dev)
endforeach()

# Programs, plugins and data (the runtime package). The programs find the data relative to their
# own folder (tools/install_dirs.hpp), so an installed tree can be moved as a whole.
set(teleop_programs teleop)
if(TELEOP_BUILD_DDS)
  list(APPEND teleop_programs master_node proxy_node slave_node setup_node link_node
       teleop_netns_exec)
endif()
install(TARGETS ${teleop_programs} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
install(TARGETS teleop_device_simulated LIBRARY DESTINATION ${TELEOP_INSTALL_PLUGINDIR}
        COMPONENT runtime)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/ DESTINATION ${TELEOP_INSTALL_DATADIR}/config
        COMPONENT runtime)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/web/ DESTINATION ${TELEOP_INSTALL_DATADIR}/web
        COMPONENT runtime)
# The page's plots (uPlot) come from npm (tools/setup.sh); without them the page draws no plots.
set(teleop_uplot ${PROJECT_SOURCE_DIR}/tools/js/node_modules/uplot)
if(EXISTS ${teleop_uplot}/dist/uPlot.esm.js)
  install(FILES ${teleop_uplot}/dist/uPlot.esm.js ${teleop_uplot}/dist/uPlot.min.css
                ${teleop_uplot}/LICENSE
          DESTINATION ${TELEOP_INSTALL_DATADIR}/vendor/uplot COMPONENT runtime)
else()
  message(STATUS "install: tools/js/node_modules/uplot missing (tools/setup.sh): the installed "
                 "`teleop view` page will draw no plots")
endif()
file(GLOB teleop_plot_scripts ${PROJECT_SOURCE_DIR}/tools/plot*.py)
install(FILES ${teleop_plot_scripts} DESTINATION ${TELEOP_INSTALL_DATADIR}/tools
        COMPONENT runtime)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/idl/ DESTINATION ${TELEOP_INSTALL_DATADIR}/idl
        COMPONENT runtime FILES_MATCHING PATTERN "*.idl")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/ros2/teleop_msgs/
        DESTINATION ${TELEOP_INSTALL_DATADIR}/ros2/teleop_msgs COMPONENT runtime)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${TELEOP_INSTALL_DOCDIR}
        COMPONENT runtime)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${TELEOP_INSTALL_DOCDIR}/docs
        COMPONENT runtime)

# CPack: two Debian packages, `teleop` (programs, plugin, data, docs) and `teleop-dev` (headers,
# static libraries, CMake and pkg-config files). tools/package.sh builds them.
set(CPACK_PACKAGE_NAME teleop)
set(CPACK_PACKAGE_VENDOR "teleop")
set(CPACK_PACKAGE_CONTACT "teleop maintainers <teleop@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "DDS-distributed haptic teleoperation with pseudoadmittance virtual fixtures")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime dev)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME teleop)
set(CPACK_DEBIAN_DEV_PACKAGE_NAME teleop-dev)
set(CPACK_COMPONENT_RUNTIME_DESCRIPTION
    "Haptic teleoperation with velocity-guiding virtual fixtures over DDS: the teleop command, the master, proxy, slave and link nodes, the simulated device plugin, configurations and the live view's page")
set(CPACK_COMPONENT_DEV_DESCRIPTION
    "Development files of teleop: headers, static libraries, find_package(teleop) and pkg-config files (teleop-core, teleop-device-plugin)")
# The runtime package's Depends come from the ELF files themselves (dpkg-shlibdeps: Fast DDS,
# yaml-cpp, spdlog/fmt, OpenSSL, zstd, lz4, zlib, libstdc++ with their versions). The plot scripts
# of `teleop sim figures` and the experiments need Python with matplotlib: recommended only.
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_RECOMMENDS "python3, python3-matplotlib, python3-yaml")
# Headers and static libraries carry no ELF dependency to read: what teleopConfig.cmake finds
# (find_dependency) and the public headers include, by Debian 12 package name.
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS
    "teleop (= ${PROJECT_VERSION}), libeigen3-dev (>= 3.4), libyaml-cpp-dev, libcli11-dev, libspdlog-dev, libfastrtps-dev (>= 2.9), libfastcdr-dev, libssl-dev, pkg-config")
include(CPack)
