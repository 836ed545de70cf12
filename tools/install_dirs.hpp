#pragma once
// Where the teleop command finds its data (docs/install.md). Installed, the data is in
// <prefix>/share/teleop, found from the program's own folder (<prefix>/bin), so an installed tree
// works wherever it is moved to; run from the build tree, it is the source tree's folders.

#include <teleop/rt/process.hpp>

#include <filesystem>
#include <string>
#include <system_error>

// The source tree's folders (tools/CMakeLists.txt) and the install tree's data folder relative to
// its program folder (GNUInstallDirs' DATADIR/teleop from BINDIR).
#ifndef TELEOP_CONFIG_DIR
#define TELEOP_CONFIG_DIR "config"
#endif
#ifndef TELEOP_TOOLS_DIR
#define TELEOP_TOOLS_DIR "tools"
#endif
#ifndef TELEOP_WEB_DIR
#define TELEOP_WEB_DIR "web"
#endif
#ifndef TELEOP_BIN_TO_DATA_DIR
#define TELEOP_BIN_TO_DATA_DIR "../share/teleop"
#endif

namespace teleop::tools {

/// `sub` of the install tree's data folder when this program runs installed (that folder has a
/// config/), else `source_dir`.
inline std::string DataDir(const std::string& sub, const std::string& source_dir) {
  const std::filesystem::path data = rt::ExecutableDir() / TELEOP_BIN_TO_DATA_DIR;
  std::error_code ec;
  if (std::filesystem::is_directory(data / "config", ec)) return (data / sub).lexically_normal();
  return source_dir;
}

/// The shipped configurations (config/*.yaml).
inline std::string ConfigDir() { return DataDir("config", TELEOP_CONFIG_DIR); }
/// The plot scripts (tools/plot*.py).
inline std::string ScriptsDir() { return DataDir("tools", TELEOP_TOOLS_DIR); }
/// The page of `teleop view` (web/).
inline std::string WebDir() { return DataDir("web", TELEOP_WEB_DIR); }
/// uPlot's files for the page (npm's tools/js/node_modules/uplot/dist in the source tree).
inline std::string UplotDir() {
  return DataDir("vendor/uplot", std::string(TELEOP_TOOLS_DIR) + "/js/node_modules/uplot/dist");
}

}  // namespace teleop::tools
