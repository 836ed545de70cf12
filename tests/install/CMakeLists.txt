# The installed package (docs/install.md): the build installed into a fresh prefix (Install.Prefix,
# the fixture of the others and of DevicePlugin.OutOfTreeBuild), separate projects built against
# it with find_package(teleop) and pkg-config, the installed programs finding their data in the
# prefix, and the Debian package in a root made of its declared dependencies (Install.Deb).
set(teleop_install_work ${CMAKE_BINARY_DIR}/install_test)
set(teleop_install_prefix ${teleop_install_work}/prefix)
set(teleop_consumer_args -DPREFIX=${teleop_install_prefix} -DGENERATOR=${CMAKE_GENERATOR}
    -DCXX=${CMAKE_CXX_COMPILER} -DLAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER})

add_test(NAME Install.Prefix
         COMMAND ${CMAKE_COMMAND} -DBINARY_DIR=${CMAKE_BINARY_DIR} -DPREFIX=${teleop_install_prefix}
                 -DLIBDIR=${CMAKE_INSTALL_LIBDIR} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
                 -DWITH_DDS=${TELEOP_BUILD_DDS} -P ${CMAKE_CURRENT_SOURCE_DIR}/install_prefix.cmake)
set_tests_properties(Install.Prefix PROPERTIES TIMEOUT 120 FIXTURES_SETUP teleop_install)

add_test(NAME Install.CoreConsumer
         COMMAND ${CMAKE_COMMAND} ${teleop_consumer_args}
                 -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/core_consumer
                 -DWORK=${teleop_install_work}/core_consumer -DRUN=passive_decay
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/build_consumer.cmake)
set_tests_properties(Install.CoreConsumer PROPERTIES TIMEOUT 300 FIXTURES_REQUIRED teleop_install
                     PASS_REGULAR_EXPRESSION "deviation")

add_test(NAME Install.PkgConfigCore
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/pkg_config_test.sh ${teleop_install_prefix}
                 ${CMAKE_INSTALL_LIBDIR} ${CMAKE_CXX_COMPILER}
                 ${CMAKE_SOURCE_DIR} ${teleop_install_work}/pkg_config)
set_tests_properties(Install.PkgConfigCore PROPERTIES TIMEOUT 300 FIXTURES_REQUIRED teleop_install)

if(TELEOP_BUILD_DDS)
  add_test(NAME Install.DdsConsumer
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/dds_consumer_test.sh ${teleop_install_prefix}
                   ${teleop_install_work}/dds_consumer ${CMAKE_COMMAND} ${teleop_consumer_args}
                   -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/dds_consumer
                   -DWORK=${teleop_install_work}/dds_consumer
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/build_consumer.cmake)
  set_tests_properties(Install.DdsConsumer PROPERTIES TIMEOUT 400 RUN_SERIAL TRUE
                       LABELS integration FIXTURES_REQUIRED teleop_install)
endif()

# The installed `teleop` uses the prefix's config/, web/ and vendor/ (not the source tree's).
add_test(NAME Install.ProgramsFindTheirData
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/installed_data_test.sh ${teleop_install_prefix}
                 ${teleop_install_work}/data)
set_tests_properties(Install.ProgramsFindTheirData PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE
                     LABELS integration FIXTURES_REQUIRED teleop_install)

# The .deb packages of tools/package.sh, from this build, unpacked into an empty root with the
# files of their declared dependencies only, where `teleop sim step` must run (needs root).
add_test(NAME Install.Deb
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/deb_root_test.sh ${CMAKE_SOURCE_DIR}
                 ${CMAKE_BINARY_DIR} ${teleop_install_work}/deb)
set_tests_properties(Install.Deb PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)
