# The DDS IDL rosidl would generate for a .msg (rosidl_adapter's msg -> idl, then the DDS
# mangling of rmw: module dds_, struct X_), for a reader of another vendor:
#   cmake -DMSG=ros2/teleop_msgs/msg/X.msg -DOUT=X_.idl -P msg_to_idl.cmake
cmake_minimum_required(VERSION 3.20)
get_filename_component(name ${MSG} NAME_WE)
file(STRINGS ${MSG} lines)
set(body "")
foreach(line IN LISTS lines)
  string(REGEX REPLACE "#.*" "" line "${line}")
  string(STRIP "${line}" line)
  if(line STREQUAL "")
    continue()
  endif()
  string(REGEX MATCH "^([a-z0-9]+(<=[0-9]+)?)(\\[(<=)?([0-9]*)\\])? ([a-z][a-z0-9_]*)$" matched
               "${line}")
  if(matched STREQUAL "")
    message(FATAL_ERROR "${MSG}: expected a field 'type[array] name', found '${line}'")
  endif()
  set(type "${CMAKE_MATCH_1}")
  set(array "${CMAKE_MATCH_3}")
  set(bounded "${CMAKE_MATCH_4}")
  set(size "${CMAKE_MATCH_5}")
  set(field "${CMAKE_MATCH_6}")
  set(map_bool boolean)
  set(map_byte octet)
  set(map_char uint8)
  set(map_uint8 uint8)
  set(map_int8 int8)
  set(map_int16 short)
  set(map_uint16 "unsigned short")
  set(map_int32 long)
  set(map_uint32 "unsigned long")
  set(map_int64 "long long")
  set(map_uint64 "unsigned long long")
  set(map_float32 float)
  set(map_float64 double)
  set(map_string string)
  if(type MATCHES "^string<=([0-9]+)$")
    set(idl "string<${CMAKE_MATCH_1}>")
  elseif(DEFINED map_${type})
    set(idl "${map_${type}}")
  else()
    message(FATAL_ERROR "${MSG}: field ${field}: expected a primitive type, found '${type}'")
  endif()
  if(array STREQUAL "")
    string(APPEND body "        ${idl} ${field};\n")
  elseif(bounded)
    string(APPEND body "        sequence<${idl}, ${size}> ${field};\n")
  elseif(size STREQUAL "")
    string(APPEND body "        sequence<${idl}> ${field};\n")
  else()
    string(APPEND body "        ${idl} ${field}[${size}];\n")
  endif()
endforeach()
file(WRITE ${OUT} "// Generated from ${MSG} by tests/ros2/cyclone/msg_to_idl.cmake: do not edit.
module teleop_msgs {
  module msg {
    module dds_ {
      @final
      struct ${name}_ {
${body}      };
    };
  };
};
")
