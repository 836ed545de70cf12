#pragma once
// What is generated from the CLI11 app itself, so it cannot drift from the command line:
// `teleop completion bash` (a bash completion script) and `teleop cli-docs` (docs/cli.md, every
// command's --help). cli_reference.cpp.

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace teleop::tools {

/// One command of the tree: its path ("teleop sim step"), subcommand names and option names
/// (long and short, each with its dashes), and which of those options take a value.
struct CommandEntry {
  const CLI::App* app = nullptr;
  std::string path;
  std::vector<std::string> subcommands;
  std::vector<std::string> options;
  std::vector<std::string> value_options;
};

/// Every command under `root` (named `root_name`), depth first in the order they were added.
/// Option groups are folded into their command; `--help` is listed like any flag.
std::vector<CommandEntry> CommandTree(const CLI::App& root, const std::string& root_name);

/// A bash completion script for `root_name`: subcommands at each level, the options of the
/// command typed so far after a `-`, file names after an option that takes a value.
std::string BashCompletion(const CLI::App& root, const std::string& root_name);

/// docs/cli.md: each command's --help, as CLI11 prints it, under a heading with its path.
/// Each `replacements` pair (from, to) is applied to the help texts (absolute build paths in the
/// defaults become placeholders, so the file does not depend on where the tree is).
std::string CliMarkdown(const CLI::App& root, const std::string& root_name,
                        const std::vector<std::pair<std::string, std::string>>& replacements);

/// Registers `teleop completion bash` and `teleop cli-docs [-o FILE] [--check FILE]`.
void RegisterCliReferenceCommands(CLI::App& app, int& exit_code);

}  // namespace teleop::tools
