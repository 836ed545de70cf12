// Writes the .msg files of ros2/teleop_msgs from the IDL built into teleop_mcap:
//   ros2_msgs_generate DIR   (DIR: ros2/teleop_msgs/msg of the source tree)
#include "msg_files.hpp"

#include <exception>
#include <fstream>
#include <iostream>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: ros2_msgs_generate DIR (expected 1 argument, found " << argc - 1 << ")\n";
    return 2;
  }
  try {
    for (const auto& [name, text] : teleop::ros2::ProjectMsgFiles()) {
      const std::string path = std::string(argv[1]) + "/" + name;
      std::ofstream out(path, std::ios::binary);
      out << text;
      if (!out) {
        std::cerr << "ros2_msgs_generate: cannot write " << path << "\n";
        return 1;
      }
      std::cout << path << "\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "ros2_msgs_generate: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
