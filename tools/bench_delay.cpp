// `teleop bench --sections delay` (issue 13 item 4, docs/passivity.md "The sweep over DDS"): the
// delay sweep of `teleop sim delay-sweep`, over DDS. Each run is `teleop launch` of
// config/slave_wall.yaml (a 0.4 N push into a stiff wall at the slave, let go at 5 s) with
// link.enabled: the master in one domain, the proxy and the slave in another, link_node delaying
// both directions by D; with and without the passivity controllers. From the master's samples
// (--record-csv): the largest running work of the device on the hand (energy pumped into it),
// the largest force, and the force's peak-to-peak over the last second before the release.
#include "bench.hpp"

#include <teleop/config/config.hpp>
#include <teleop/rt/process.hpp>

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace teleop::tools::benchmarks {
namespace {

constexpr double kReleaseS = 5.0;   // slave_wall.yaml's operator.release_at, s.
constexpr double kDurationS = 6.5;  // Launch duration, s.

struct MasterRow {
  double t = 0.0;
  double f[3] = {0, 0, 0};  // Applied force, N.
  double v[3] = {0, 0, 0};  // Velocity, m/s.
};

std::vector<MasterRow> ReadMasterRows(const fs::path& csv) {
  std::ifstream in(csv);
  if (!in) throw std::runtime_error("bench delay: no CSV " + csv.string());
  std::vector<MasterRow> rows;
  std::string line;
  std::getline(in, line);  // Header: t_s,node,id,px,py,pz,fx,fy,fz,gx,gy,gz,status,flags.
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string cell;
    std::vector<std::string> cells;
    while (std::getline(fields, cell, ',')) cells.push_back(cell);
    if (cells.size() < 12 || cells[1] != "master") continue;
    MasterRow r;
    r.t = std::stod(cells[0]);
    for (int k = 0; k < 3; ++k) {
      r.f[k] = std::stod(cells[6 + k]);
      r.v[k] = std::stod(cells[9 + k]);
    }
    rows.push_back(r);
  }
  return rows;
}

json Summarise(const std::vector<MasterRow>& rows) {
  json r;
  r["master_samples"] = rows.size();
  if (rows.size() < 100) return r;
  double work = 0.0, pumped = 0.0, max_force = 0.0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const MasterRow& a = rows[i - 1];
    const double dt = std::min(rows[i].t - a.t, 0.01);  // A gap counts at most 10 ms.
    work += (a.f[0] * a.v[0] + a.f[1] * a.v[1] + a.f[2] * a.v[2]) * dt;
    pumped = std::max(pumped, work);
    max_force = std::max(max_force, std::hypot(a.f[0], a.f[1], a.f[2]));
  }
  // The operator's clock starts with the master: its first sample is t = 0 of the script.
  const double release = rows.front().t + kReleaseS;
  double lo = INFINITY, hi = -INFINITY;
  for (const MasterRow& row : rows) {
    if (row.t < release - 1.0 || row.t >= release) continue;
    const double f = std::hypot(row.f[0], row.f[1], row.f[2]);
    lo = std::min(lo, f);
    hi = std::max(hi, f);
  }
  r["energy_pumped_J"] = pumped;
  r["final_work_J"] = work;
  r["max_force_N"] = max_force;
  r["late_force_pp_N"] = hi >= lo ? hi - lo : kNaN;
  return r;
}

}  // namespace

json RunDelaySweepOverDds(Settings& s, std::vector<Goal>& goals) {
  const std::vector<double> delays_ms =
      s.quick ? std::vector<double>{5.0, 30.0} : std::vector<double>{1, 5, 10, 30, 100, 200};
  const fs::path base_path = fs::path(s.config_dir) / "slave_wall.yaml";
  const std::string base = ReadText(base_path);
  json section;
  section["config"] = "config/slave_wall.yaml";
  section["duration_s"] = kDurationS;
  double worst_on = -INFINITY;
  for (double delay : delays_ms) {
    for (bool tdpa : {false, true}) {
      const int id = ++s.run_counter;
      const std::string name =
          "delay_" + std::to_string(static_cast<int>(delay)) + "ms_" + (tdpa ? "on" : "off");
      YAML::Node root = YAML::Load(base);
      root["dds"]["domain"] = s.domain;
      root["dds"]["namespace"] = "bench_delay_" + std::to_string(id);
      root["link"]["enabled"] = true;
      root["link"]["domain"] = s.domain + 1;
      root["link"]["a_to_b"]["delay_ms"] = delay;
      root["link"]["b_to_a"]["delay_ms"] = delay;
      root["passivity"]["enabled"] = tdpa;
      YAML::Emitter emitter;
      emitter << root;
      const std::string yaml = std::string(emitter.c_str()) + "\n";
      config::LoadConfigText(yaml, base_path.string() + " (teleop bench overrides)");
      const fs::path config = s.raw / (name + ".yaml");
      const fs::path csv = s.raw / (name + ".csv");
      std::ofstream(config) << yaml;
      std::cout << "  " << name << "..." << std::flush;
      rt::ChildProcess launch((fs::path(s.bin_dir) / "teleop").string(),
                              {"launch", config.string(), "--insecure", "--duration",
                               std::to_string(kDurationS), "--record-csv", csv.string()},
                              (s.raw / (name + ".log")).string());
      if (!launch.Wait(kDurationS + 60.0)) launch.Stop(SIGINT, 5.0);
      json run = Summarise(ReadMasterRows(csv));
      run["delay_ms"] = delay;
      run["tdpa"] = tdpa;
      run["launch_exit"] = launch.DescribeExit();
      std::cout << " pumped " << Fmt(run.value("energy_pumped_J", json(nullptr)), 4)
                << " J, max force " << Fmt(run.value("max_force_N", json(nullptr)), 2)
                << " N, late p-p " << Fmt(run.value("late_force_pp_N", json(nullptr)), 3) << " N\n";
      if (tdpa) worst_on = std::max(worst_on, Num(run, "/energy_pumped_J"));
      section["runs"].push_back(run);
    }
  }
  goals.push_back({"energy pumped into the hand with TDPA, worst delay (DDS, link_node)", worst_on,
                   "<=", 0.005, "J"});
  return section;
}

}  // namespace teleop::tools::benchmarks
