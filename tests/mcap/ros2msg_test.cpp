// ros2msg schemas from IDL (docs/recording.md): the mapping, dependencies, errors, and the
// project's own IDL as built into teleop_mcap.
#include <teleop/mcap/ros2msg.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace teleop::mcap {
namespace {

TEST(Ros2Msg, MapsIdlTypesAsRosidlDoes) {
  const std::string idl =
      "// comment\n#include \"x.idl\"\nmodule pkg { module msg {\n"
      "  @extensibility(FINAL)\n  struct T {\n"
      "    unsigned long long a; long long b; unsigned long c; long d; short e;\n"
      "    unsigned short f; octet g; boolean h; double i[3]; float j; /* block */\n"
      "    string k; string<8> l; sequence<double> m; sequence<long, 4> n;\n"
      "  };\n}; };\n";
  const auto structs = ParseIdl(idl, "t.idl");
  ASSERT_EQ(structs.size(), 1u);
  EXPECT_EQ(structs[0].full_name, "pkg/msg/T");
  EXPECT_EQ(Ros2MsgSchema("pkg/msg/T", structs),
            "uint64 a\nint64 b\nuint32 c\nint32 d\nint16 e\nuint16 f\nuint8 g\nbool h\n"
            "float64[3] i\nfloat32 j\nstring k\nstring<=8 l\nfloat64[] m\nint32[<=4] n\n");
}

TEST(Ros2Msg, PutsDependenciesAfterTheRootOnceEach) {
  const std::string idl =
      "module builtin_interfaces { module msg { struct Time { long sec; unsigned long nanosec; };"
      " }; };\n"
      "module pkg { module msg {\n"
      "  struct Inner { builtin_interfaces::msg::Time t; double v; };\n"
      "  struct Outer { Inner a; Inner b[2]; builtin_interfaces::msg::Time stamp; };\n"
      "}; };\n";
  const auto structs = ParseIdl(idl, "dep.idl");
  const std::string line(80, '=');
  EXPECT_EQ(Ros2MsgSchema("pkg/msg/Outer", structs),
            "pkg/Inner a\npkg/Inner[2] b\nbuiltin_interfaces/Time stamp\n" + line +
                "\nMSG: pkg/msg/Inner\nbuiltin_interfaces/Time t\nfloat64 v\n" + line +
                "\nMSG: builtin_interfaces/msg/Time\nint32 sec\nuint32 nanosec\n");
}

TEST(Ros2Msg, ErrorsNameTheFileAndTheToken) {
  try {
    ParseIdl("module pkg { module msg { struct T { double x }; }; };", "bad.idl");
    FAIL();
  } catch (const IdlError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.idl: expected ';', found '}'"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ParseIdl("module pkg { struct T { double x; }; };", "flat.idl"), IdlError);
  EXPECT_THROW(ParseIdl("module pkg { module msg { enum E { A }; }; };", "enum.idl"), IdlError);
  EXPECT_THROW(Ros2MsgSchema("pkg/msg/Missing", {}), IdlError);
}

TEST(Ros2Msg, TheProjectIdlIsBuiltIn) {
  // One entry per file of idl/, as the source tree has them now.
  std::size_t files = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(TELEOP_TEST_SOURCE_DIR) + "/idl")) {
    files += entry.path().extension() == ".idl" ? 1 : 0;
  }
  EXPECT_GE(files, 10u);
  EXPECT_EQ(ProjectIdl().size(), files);
  const std::string master = Ros2MsgSchema("teleop_msgs/msg/MasterState", ProjectStructs());
  EXPECT_EQ(master.rfind("uint64 seq\nint64 stamp_ns\nuint32 source_id\nfloat64[3] position\n", 0),
            0u)
      << master;
  const std::string trajectory = Ros2MsgSchema("teleop_msgs/msg/Trajectory", ProjectStructs());
  EXPECT_NE(trajectory.find("string curve_type\n"), std::string::npos);
  EXPECT_NE(trajectory.find("float64[] points\n"), std::string::npos);
}

}  // namespace
}  // namespace teleop::mcap
