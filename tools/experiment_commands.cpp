// `teleop sim experiment NAME ...`: the section VI experiments and the pause demonstration.
#include "cli_checks.hpp"
#include "commands.hpp"
#include "install_dirs.hpp"
#include "progress.hpp"

#include <teleop/config/sim_params.hpp>
#include <teleop/sim/experiments.hpp>
#include <teleop/sim/population.hpp>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

namespace teleop::tools {
namespace {

struct ExperimentOptions {
  std::string name;
  std::string config = ConfigDir() + "/experiment_omni.yaml";
  int trials = 10;
  std::uint64_t seed = 1;
  std::string out = "out/experiments";
  double duration = 20.0;
  bool plot = true;
  int population = 0;  ///< > 0: that many operators drawn from docs/operator.md's ranges.
  std::uint64_t population_seed = 1;
  int threads = 0;  ///< 0: std::thread::hardware_concurrency().
  bool inertia_model = false;
};

void Plot(const std::string& kind, const std::string& dir) {
  const std::string command =
      "/usr/bin/python3 '" + ScriptsDir() + "/plot_experiments.py' " + kind + " '" + dir + "'";
  if (std::system(command.c_str()) != 0) {
    throw std::runtime_error("plotting failed: " + command +
                             " (needs python3-matplotlib; --no-plot skips it)");
  }
}

void Run(const ExperimentOptions& o) {
  sim::ExperimentSetup setup;
  setup.device = config::ExperimentDeviceFor(config::LoadConfigFile(o.config));
  setup.trials = o.trials;
  setup.seed = o.seed;
  setup.inertia_model = o.inertia_model;
  if (o.population > 0) {
    if (o.name == "pause") {
      throw std::invalid_argument(
          "--population: expected speed-matching, speed-discovery, trajectory-matching or all "
          "(the population runs the whole section VI protocol), found 'pause'");
    }
    sim::PopulationSetup population;
    population.base = setup;
    population.operators = o.population;
    population.population_seed = o.population_seed;
    population.threads = o.threads > 0
                             ? o.threads
                             : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
    population.discovery_duration = o.duration;
    const std::string dir = o.out + "/population";
    std::cout << "population: " << o.population << " operators, whole section VI protocol, "
              << population.threads << " threads ...\n"
              << std::flush;
    std::optional<Progress> progress(std::in_place, "population: operators", o.population);
    population.on_operator_done = [&progress] { progress->Advance(); };
    const sim::PopulationResult result = sim::RunPopulation(population);
    progress.reset();
    sim::WritePopulation(result, dir);
    for (const auto& c : result.claims) {
      std::cout << "  " << c.id << ": " << c.count << "/" << o.population << "\n";
    }
    std::cout << "population: " << result.seconds << " s; wrote " << dir
              << "/report.md, operators.csv, claims.csv, comparisons.csv\n";
    return;
  }
  if (o.name == "all") {
    throw std::invalid_argument("experiment: 'all' needs --population N");
  }
  const std::string dir = o.out + "/" + o.name;
  std::optional<Progress> progress(std::in_place, o.name);  // Elapsed time; reset before output.
  if (o.name == "speed-matching") {
    const sim::SpeedMatchingTask task;
    sim::WriteSpeedMatching(sim::RunSpeedMatching(setup, task), task, dir);
    progress.reset();
    if (o.plot) Plot("speed-matching", dir);
    std::cout << "speed matching: wrote " << dir << "/table2.md\n";
  } else if (o.name == "speed-discovery") {
    sim::WriteSpeedDiscovery(sim::RunSpeedDiscovery(setup, o.duration), dir);
    progress.reset();
    if (o.plot) Plot("speed-discovery", dir);
    std::cout << "speed discovery: wrote " << dir << "/table.md\n";
  } else if (o.name == "trajectory-matching") {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw std::runtime_error("--out: cannot create '" + dir + "': " + ec.message());
    const sim::TrajectoryTask task;
    sim::WriteTrajectoryMatching(
        sim::RunTrajectoryMatching(setup, task, dir + "/demonstration.rec"), dir);
    progress.reset();
    if (o.plot) Plot("trajectory-matching", dir);
    std::cout << "trajectory matching: wrote " << dir << "/table3.md and demonstration.rec\n";
  } else if (o.name == "pause") {
    sim::WritePauseDemonstration(sim::RunPauseDemonstration(setup), dir);
    progress.reset();
    if (o.plot) Plot("pause", dir);
    std::cout << "pause demonstration: wrote " << dir << "/table.md\n";
  } else {
    throw std::invalid_argument(
        "experiment: expected speed-matching, speed-discovery, "
        "trajectory-matching or pause, found '" +
        o.name + "'");
  }
}

}  // namespace

void RegisterExperimentCommands(CLI::App& sim, int& exit_code) {
  auto options = std::make_shared<ExperimentOptions>();
  CLI::App* experiment = sim.add_subcommand(
      "experiment",
      "section VI experiments: speed-matching (table II), speed-discovery "
      "(figure 5), trajectory-matching (table III), pause (a paused demonstration)");
  experiment->add_option("name", options->name, "experiment")
      ->required()
      ->check(CLI::IsMember(
          {"speed-matching", "speed-discovery", "trajectory-matching", "pause", "all"}));
  experiment->add_option("--config", options->config, "device configuration")
      ->check(CLI::ExistingFile);
  experiment->add_option("--trials", options->trials, "trials per condition")
      ->check(CLI::Range(1, 1000));
  experiment->add_option("--seed", options->seed, "random seed (std::mt19937_64)");
  experiment->add_option("--out", options->out, "output folder (a sub-folder per experiment)");
  experiment->add_option("--duration", options->duration, "speed-discovery trial length, s")
      ->check(Duration(true));
  experiment->add_flag("!--no-plot", options->plot, "CSVs and tables only");
  experiment->add_flag("--inertia-model", options->inertia_model,
                       "the operator's internal model of the tool includes its inertia, not only "
                       "its drag (docs/operator.md)");
  experiment
      ->add_option("--population", options->population,
                   "N operators drawn from docs/operator.md's ranges, each running the "
                   "whole section VI protocol (writes <out>/population)")
      ->check(CLI::Range(2, 100000));
  experiment->add_option("--population-seed", options->population_seed,
                         "seed of the population's draws and runs");
  experiment
      ->add_option("--threads", options->threads,
                   "worker threads for --population (0: all cores; results do not depend "
                   "on it)")
      ->check(CLI::Range(0, 256));
  experiment->callback([options, &exit_code] {
    Run(*options);
    exit_code = 0;
  });
}

}  // namespace teleop::tools
