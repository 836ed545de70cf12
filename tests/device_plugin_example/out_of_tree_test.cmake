# ctest DevicePlugin.OutOfTreeBuild (cmake -P): configures and builds this folder as a separate
# project against the install tree of Install.Prefix (find_package(teleop COMPONENTS
# device_plugin)), then loads the plugin it built through the ABI and steps it
# (teleop_device_check). Variables: PREFIX, EXAMPLE_SOURCE_DIR, WORK_DIR, DEVICE_CHECK.
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  message(STATUS "${out}")
endfunction()
run(${CMAKE_COMMAND} -S ${EXAMPLE_SOURCE_DIR} -B ${WORK_DIR}/build -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_PREFIX_PATH=${PREFIX} -DCMAKE_FIND_PACKAGE_NO_PACKAGE_REGISTRY=ON)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
run(${DEVICE_CHECK} ${WORK_DIR}/build/libexample_device.so --cycles 2000 --expect-name example_spring
    --expect-max-force 2)
