# ctest DevicePlugin.OutOfTreeBuild (cmake -P): installs the plugin header of the teleop build
# into a temporary prefix, configures and builds this folder as a separate project against it,
# then loads the plugin it built through the ABI and steps it (teleop_device_check).
# Variables: TELEOP_BINARY_DIR, EXAMPLE_SOURCE_DIR, WORK_DIR, DEVICE_CHECK.
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  message(STATUS "${out}")
endfunction()
run(${CMAKE_COMMAND} --install ${TELEOP_BINARY_DIR} --prefix ${WORK_DIR}/prefix)
if(NOT EXISTS ${WORK_DIR}/prefix/include/teleop/device/teleop_device_plugin.h)
  message(FATAL_ERROR "the plugin header was not installed")
endif()
run(${CMAKE_COMMAND} -S ${EXAMPLE_SOURCE_DIR} -B ${WORK_DIR}/build -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
run(${DEVICE_CHECK} ${WORK_DIR}/build/libexample_device.so --cycles 2000 --expect-name example_spring
    --expect-max-force 2)
