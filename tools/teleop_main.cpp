// build/bin/teleop: one entry point for simulations, launching and steering the system.
#include "cli_reference.hpp"
#include "commands.hpp"
#ifdef TELEOP_WITH_DDS
#include "mcap_commands.hpp"
#endif

#include <teleop/config/config.hpp>
#include <teleop/config/schema.hpp>
#include <teleop/core/types.hpp>

#include <fstream>
#include <iostream>
#include <string>

int main(int argc, char** argv) {
  CLI::App app{
      "teleop: DDS-distributed haptic teleoperation with velocity-guiding virtual "
      "fixtures (Dynamic Guidance with Pseudoadmittance Virtual Fixtures)"};
  app.require_subcommand(1);
  int exit_code = 0;
  teleop::tools::RegisterSimCommands(app, exit_code);
#ifdef TELEOP_WITH_DDS
  teleop::tools::RegisterDdsCommands(app, exit_code);
  teleop::tools::RegisterRecordCommand(app, exit_code);
  teleop::tools::RegisterReplayCommand(app, exit_code);
  teleop::tools::RegisterKeysCommand(app, exit_code);
  teleop::tools::RegisterLinkCommands(app, exit_code);
  teleop::tools::RegisterDoctorCommand(app, exit_code);
  teleop::tools::RegisterMirrorCommand(app, exit_code);
#endif
#ifdef TELEOP_WITH_VIEW
  teleop::tools::RegisterViewCommand(app, exit_code);
#endif
#ifdef TELEOP_WITH_BENCH
  teleop::tools::RegisterBenchCommands(app, exit_code);
#endif
  // `teleop config-docs [-o docs/configuration.md]`: every key, from the configuration's tables.
  std::string docs_path;
  auto* docs = app.add_subcommand("config-docs",
                                  "Print docs/configuration.md (every configuration key with its "
                                  "unit, range, default and meaning) from the schema tables");
  docs->add_option("-o,--output", docs_path, "Write it to this file instead of stdout");
  docs->callback([&] {
    const std::string text = teleop::config::schema::ConfigurationMarkdown();
    if (docs_path.empty()) {
      std::cout << text;
      return;
    }
    std::ofstream out(docs_path);
    out << text;
    if (!out) {
      std::cerr << "teleop config-docs: cannot write " << docs_path << "\n";
      exit_code = 1;
    }
  });
  // `teleop completion bash`, `teleop cli-docs`: generated from everything registered above.
  teleop::tools::RegisterCliReferenceCommands(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return app.exit(error);
  } catch (const teleop::config::ConfigError& error) {
    std::cerr << "teleop: " << error.what() << "\n";
    return 2;
  } catch (const teleop::core::ParameterError& error) {
    std::cerr << "teleop: invalid parameters:\n" << error.what() << "\n";
    return 2;
  } catch (const std::exception& error) {
    std::cerr << "teleop: " << error.what() << "\n";
    return 1;
  }
  return exit_code;
}
