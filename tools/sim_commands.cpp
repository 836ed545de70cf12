// `teleop sim ...`: deterministic in-process simulations of section V.
#include "cli_checks.hpp"
#include "commands.hpp"
#include "install_dirs.hpp"
#include "progress.hpp"

#include <teleop/config/sim_params.hpp>
#include <teleop/core/constants.hpp>
#include <teleop/recording/trajectory.hpp>
#include <teleop/sim/delay_sweep.hpp>
#include <teleop/sim/section5.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

namespace teleop::tools {
namespace {

using teleop::core::kPi;

struct StepOptions {
  std::string config = ConfigDir() + "/paper_table1.yaml";
  std::string fixture = "passive";
  std::string speed_guidance = "on";
  double duration = 20.0;
  double release_at = -1.0;
  double rate = 1000.0;
  std::string csv;
};

struct FiguresOptions {
  std::string config = ConfigDir() + "/paper_table1.yaml";
  std::string out = "out/section5";
  double duration = 150.0;
  double release_at = 50.0;
  bool plot = true;
};

core::FixtureSelection ParseSelection(const std::string& fixture, const std::string& guidance) {
  core::FixtureSelection selection;
  if (!core::ParseFixtureKind(fixture, selection.kind)) {
    throw std::invalid_argument(
        "--fixture: expected freehand, direct_active, active or passive, "
        "found '" +
        fixture + "'");
  }
  selection.speed_guidance = guidance == "on";
  return selection;
}

void WriteTrace(const std::string& path, const std::vector<sim::SimSample>& samples) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("--csv: cannot write '" + path + "'");
  // The 1-DOF case of section V: the x components.
  out << "t,x_m,v_m,x_p,v_p,f_h,f_cm\n";
  char line[256];
  for (const auto& s : samples) {
    std::snprintf(line, sizeof line, "%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", s.time,
                  s.master_position.x(), s.master_velocity.x(), s.proxy_position.x(),
                  s.proxy_velocity.x(), s.hand_force.x(), s.coupling_force.x());
    out << line;
  }
  if (!out) throw std::runtime_error("--csv: writing '" + path + "' failed");
}

void RunStep(const StepOptions& options) {
  config::TeleopConfig base = config::LoadConfigFile(options.config);
  base.sim.rate_hz = options.rate;
  const sim::SimParams params = sim::Section5Params(
      config::SimParamsFor(base), ParseSelection(options.fixture, options.speed_guidance),
      options.duration, options.release_at);
  WriteTrace(options.csv,
             sim::RunSimulation(params, recording::BuildGuidanceField(base.trajectory)));
}

struct StepSummary {
  double peak_velocity = 0, peak_time = 0, final_velocity = 0, final_proxy_velocity = 0;
  double velocity_at_release = 0, max_after_release_tail = 0;
};

StepSummary Summarise(const std::vector<sim::SimSample>& samples, double release_at) {
  StepSummary summary;
  for (const auto& s : samples) {
    const double v = s.master_velocity.x();
    if ((release_at < 0 || s.time < release_at) && v > summary.peak_velocity) {
      summary.peak_velocity = v;
      summary.peak_time = s.time;
    }
    if (release_at >= 0 && std::abs(s.time - release_at) < 1e-9) summary.velocity_at_release = v;
  }
  summary.final_velocity = samples.back().master_velocity.x();
  summary.final_proxy_velocity = samples.back().proxy_velocity.x();
  return summary;
}

void RunFigures(const FiguresOptions& options) {
  std::error_code ec;
  std::filesystem::create_directories(options.out, ec);
  if (ec) throw std::runtime_error("--out: cannot create '" + options.out + "': " + ec.message());
  const config::TeleopConfig base = config::LoadConfigFile(options.config);
  const auto field = recording::BuildGuidanceField(base.trajectory);
  std::ofstream report(options.out + "/report.md");
  report << "# Section V reproduced\n\nParameters: `" << options.config << "` (table I). Step of "
         << base.op.step_force.x() << " from rest at t = 0";
  if (options.release_at >= 0) report << ", released at t = " << options.release_at << " s";
  report << "; 1 kHz lockstep simulation of the same core the proxy node runs.\n\n"
         << "| fixture | speed guidance | peak v_m | at t (s) | v_m at release | v_m at end "
            "| v_p at end |\n|---|---|---|---|---|---|---|\n";
  std::optional<Progress> progress(std::in_place, "figures: runs", 4);
  for (const char* fixture : {"active", "passive"}) {
    for (const char* guidance : {"off", "on"}) {
      const sim::SimParams params =
          sim::Section5Params(config::SimParamsFor(base), ParseSelection(fixture, guidance),
                              options.duration, options.release_at);
      const auto samples = sim::RunSimulation(params, field);
      WriteTrace(options.out + "/step_" + fixture + "_sg_" + guidance + ".csv", samples);
      const StepSummary s = Summarise(samples, options.release_at);
      char row[256];
      std::snprintf(row, sizeof row, "| %s | %s | %.4g | %.3f | %.4g | %.3g | %.3g |\n", fixture,
                    guidance, s.peak_velocity, s.peak_time, s.velocity_at_release, s.final_velocity,
                    s.final_proxy_velocity);
      report << row;
      progress->Advance();
    }
  }
  progress.reset();
  // The closed form of section V.A for the same parameters.
  {
    std::ofstream analytic(options.out + "/active_analytic.csv");
    analytic << "t,v_m\n";
    const double rate = sim::ActiveRate(base.engine);
    for (int i = 0; i <= static_cast<int>(options.duration * 1000); ++i) {
      const double t = i * 1e-3;
      analytic << t << ","
               << sim::ActiveStepVelocity(base.master_plant.mass, base.engine.coupling.stiffness,
                                          rate, base.op.step_force.x(), t)
               << "\n";
    }
    report << "\nActive fixture, closed form of G(s) (section V.A) with a = " << rate
           << " 1/s: steady velocity f_h a / K_r = "
           << base.op.step_force.x() * rate / base.engine.coupling.stiffness << ".\n";
  }
  // Figure 1: velocity magnitude by direction of the passive fixture.
  {
    std::ofstream polar(options.out + "/passive_attenuation.csv");
    polar << "angle,speed_per_force\n";
    const double k_s = base.engine.admittance.velocity_scale;
    for (int i = 0; i <= 360; ++i) {
      const double angle = (i - 180) * kPi / 180.0;
      polar << angle << "," << sim::PassiveSpeedPerForce(base.engine, k_s, angle) << "\n";
    }
  }
  report << "\nFigures: `fig1_passive_attenuation.png`, `fig2_active_step.png`, "
            "`fig3_passive_step.png`.\n";
  report.close();
  if (options.plot) {
    const std::string command =
        "/usr/bin/python3 '" + ScriptsDir() + "/plot_section5.py' '" + options.out + "'";
    if (std::system(command.c_str()) != 0) {
      throw std::runtime_error("plotting failed: " + command +
                               " (needs python3-matplotlib; --no-plot skips it)");
    }
  }
  std::cout << "section V: wrote " << options.out << "/report.md, CSVs and figures\n";
}

struct DelaySweepCommandOptions {
  std::string config = ConfigDir() + "/slave_wall.yaml";
  std::string out = "out/delay_sweep";
  double wall_stiffness = 20000.0;
  bool plot = true;
};

// `teleop sim delay-sweep` (issue 13, docs/passivity.md).
void RunDelaySweepCommand(const DelaySweepCommandOptions& options) {
  std::error_code ec;
  std::filesystem::create_directories(options.out, ec);
  if (ec) throw std::runtime_error("--out: cannot create '" + options.out + "': " + ec.message());
  sim::DelaySweepOptions sweep;
  sweep.wall_stiffness = options.wall_stiffness;
  const config::TeleopConfig config = config::LoadConfigFile(options.config);
  {
    Progress progress("delay sweep: runs", static_cast<int>(2 * sweep.delays.size()));
    sweep.on_run_done = [&progress] { progress.Advance(); };
    sim::RunDelaySweep(config::SimParamsFor(config),
                       *recording::BuildGuidanceField(config.trajectory), sweep, options.out);
  }
  if (options.plot) {
    const std::string command =
        "/usr/bin/python3 '" + ScriptsDir() + "/plot_delay_sweep.py' '" + options.out + "'";
    if (std::system(command.c_str()) != 0) {
      throw std::runtime_error("plotting failed: " + command +
                               " (needs python3-matplotlib; --no-plot skips it)");
    }
  }
  std::cout << "delay sweep: wrote " << options.out << "/delay_sweep.md, CSVs and figures\n";
}

}  // namespace

void RegisterSimCommands(CLI::App& app, int& exit_code) {
  CLI::App* sim = app.add_subcommand("sim", "in-process lockstep simulations (section V)");
  sim->require_subcommand(1);
#ifdef TELEOP_WITH_EXPERIMENTS
  RegisterExperimentCommands(*sim, exit_code);
#endif

  auto step_options = std::make_shared<StepOptions>();
  CLI::App* step = sim->add_subcommand("step", "1-DOF step response of section V");
  step->add_option("--config", step_options->config, "configuration (default: table I)")
      ->check(CLI::ExistingFile);
  step->add_option("--fixture", step_options->fixture, "freehand|direct_active|active|passive")
      ->check(CLI::IsMember({"freehand", "direct_active", "active", "passive"}));
  step->add_option("--speed-guidance", step_options->speed_guidance, "on|off")
      ->check(CLI::IsMember({"on", "off"}));
  step->add_option("--duration", step_options->duration, "simulated time, s")
      ->check(Duration(true));
  step->add_option("--release-at", step_options->release_at,
                   "hand force zero from this time on, s (zero-input response)")
      ->check(Duration());
  step->add_option("--rate", step_options->rate, "simulation rate, Hz (one row per period)")
      ->check(Finite(10.0, 1e6, "Hz"));
  step->add_option("--csv", step_options->csv, "output CSV: t,x_m,v_m,x_p,v_p,f_h,f_cm")
      ->required();
  step->callback([step_options, &exit_code] {
    RunStep(*step_options);
    exit_code = 0;
  });

  auto figures_options = std::make_shared<FiguresOptions>();
  CLI::App* figures =
      sim->add_subcommand("figures", "figures 1-3 of the paper as PNG, CSVs and a report");
  figures->add_option("--config", figures_options->config, "configuration (default: table I)")
      ->check(CLI::ExistingFile);
  figures->add_option("--out", figures_options->out, "output folder");
  figures->add_option("--duration", figures_options->duration, "simulated time, s")
      ->check(Duration(true));
  figures->add_option("--release-at", figures_options->release_at, "release time, s")
      ->check(Duration());
  figures->add_flag("!--no-plot", figures_options->plot, "write CSVs and report only");
  figures->callback([figures_options, &exit_code] {
    RunFigures(*figures_options);
    exit_code = 0;
  });

  auto sweep_options = std::make_shared<DelaySweepCommandOptions>();
  CLI::App* sweep = sim->add_subcommand(
      "delay-sweep", "stiff wall through a delayed channel, 1-200 ms, TDPA on and off");
  sweep->add_option("--config", sweep_options->config, "configuration with a slave")
      ->check(CLI::ExistingFile);
  sweep->add_option("--out", sweep_options->out, "output folder");
  sweep->add_option("--wall-stiffness", sweep_options->wall_stiffness, "N/m")
      ->check(CLI::PositiveNumber);
  sweep->add_flag("!--no-plot", sweep_options->plot, "write CSVs and the table only");
  sweep->callback([sweep_options, &exit_code] {
    RunDelaySweepCommand(*sweep_options);
    exit_code = 0;
  });
}

}  // namespace teleop::tools
