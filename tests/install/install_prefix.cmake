# ctest Install.Prefix (cmake -P): installs the build into a fresh PREFIX and checks the layout
# (GNU standard places) and that no installed CMake or pkg-config file names the build or source
# tree. Variables: BINARY_DIR, PREFIX, LIBDIR, SOURCE_DIR, WITH_DDS.
file(REMOVE_RECURSE ${PREFIX})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BINARY_DIR} --prefix ${PREFIX}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc}):\n${out}\n${err}")
endif()
set(expected
    bin/teleop
    ${LIBDIR}/libteleop_core.a ${LIBDIR}/libteleop_sim.a ${LIBDIR}/libteleop_device.a
    ${LIBDIR}/teleop/libteleop_device_simulated.so
    ${LIBDIR}/cmake/teleop/teleopConfig.cmake ${LIBDIR}/cmake/teleop/teleopConfigVersion.cmake
    ${LIBDIR}/cmake/teleop/teleopTargets.cmake
    ${LIBDIR}/pkgconfig/teleop-core.pc ${LIBDIR}/pkgconfig/teleop-device-plugin.pc
    include/teleop/core/engine.hpp include/teleop/device/teleop_device_plugin.h
    include/teleop/sim/lockstep.hpp include/teleop/config/config.hpp
    share/teleop/config/demo.yaml share/teleop/config/paper_table1.yaml
    share/teleop/web/index.html share/teleop/web/app.js share/teleop/tools/plot_section5.py
    share/teleop/tools/plotting.py share/teleop/idl/MasterState.idl
    share/teleop/ros2/teleop_msgs/package.xml
    share/doc/teleop/README.md share/doc/teleop/docs/install.md)
if(WITH_DDS)
  list(APPEND expected bin/master_node bin/proxy_node bin/slave_node bin/setup_node bin/link_node
       ${LIBDIR}/libteleop_dds.a ${LIBDIR}/libteleop_msgs.a include/teleop/dds/participant.hpp
       include/teleop_msgs/msg/MasterState.h include/teleop_msgs/msg/MasterStatePubSubTypes.h)
endif()
set(missing "")
foreach(path ${expected})
  if(NOT EXISTS ${PREFIX}/${path})
    string(APPEND missing "  ${path}\n")
  endif()
endforeach()
if(missing)
  message(FATAL_ERROR "not installed under ${PREFIX}:\n${missing}")
endif()
file(GLOB_RECURSE package_files ${PREFIX}/${LIBDIR}/cmake/*.cmake ${PREFIX}/${LIBDIR}/pkgconfig/*.pc)
foreach(file ${package_files})
  file(READ ${file} text)
  foreach(tree ${BINARY_DIR} ${SOURCE_DIR})
    string(FIND "${text}" "${tree}" at)
    if(NOT at EQUAL -1)
      message(FATAL_ERROR "${file} names ${tree}: the installed package must not")
    endif()
  endforeach()
endforeach()
list(LENGTH expected n)
message(STATUS "installed into ${PREFIX}: ${n} expected files present")
