#pragma once
// ros2msg schemas (the `.msg` text MCAP's ros2 profile stores) derived from OMG IDL, so that a
// recording's schema is the IDL the nodes were built from (idl/*.idl, embedded at build time:
// the two cannot drift).
//
// Mapping (rosidl's, ros2/rosidl rosidl_adapter): boolean->bool, octet->uint8, short->int16,
// long->int32, long long->int64 (unsigned: uintN), float->float32, double->float64,
// string->string, string<N>->string<=N, T x[N]->T[N] x, sequence<T>->T[], sequence<T,N>->T[<=N],
// a struct pkg::msg::X -> pkg/X. Dependencies follow the root definition, each after a line of 80
// '=' and "MSG: pkg/msg/X".

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace teleop::mcap {

class IdlError : public std::runtime_error {
 public:
  explicit IdlError(const std::string& message) : std::runtime_error(message) {}
};

/// One field of a parsed IDL struct, in ros2msg spelling.
struct MsgField {
  std::string type;  ///< "float64", "uint32", "string", "pkg/X" (struct), ...
  std::string name;
  std::string array;       ///< "" | "[3]" | "[]" | "[<=8]"
  std::string dependency;  ///< "pkg/msg/X" for a struct field, else "".
};
struct MsgStruct {
  std::string full_name;  ///< "pkg/msg/X" (the modules, then the struct name).
  std::vector<MsgField> fields;
};

/// Parses every struct of `idl` (comments, annotations, #include lines ignored). Throws IdlError
/// naming `file`, the token expected and the one found.
std::vector<MsgStruct> ParseIdl(const std::string& idl, const std::string& file);

/// The ros2msg text of `root` ("pkg/msg/X") with its dependencies, from `structs`. Throws
/// IdlError for an unknown root or dependency.
std::string Ros2MsgSchema(const std::string& root, const std::vector<MsgStruct>& structs);

/// The IDL files of idl/ as built into this library: file name -> text.
const std::map<std::string, std::string>& ProjectIdl();
/// Every struct of ProjectIdl().
const std::vector<MsgStruct>& ProjectStructs();

}  // namespace teleop::mcap
