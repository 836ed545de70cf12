#include <teleop/sim/delay_sweep.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace teleop::sim {

DelayedRunOptions DelaySweepRun(const DelaySweepOptions& options, double delay, bool tdpa) {
  DelayedRunOptions o;
  o.with_slave = true;
  o.forward.delay = o.backward.delay = delay;
  o.forward.seed = 11;
  o.backward.seed = 12;
  o.passivity.enabled = tdpa;
  o.hand.push_speed = 0.1;
  o.hand.push_distance = 0.025;
  o.hand.start_at = 2.0 * delay + 0.05;
  o.hand.release_at = o.hand.start_at + options.release_at;
  o.duration = o.hand.release_at + options.tail;
  return o;
}

DelaySweepRow SummariseDelayRun(const DelayedRunResult& result, double delay, bool tdpa,
                                double release_at) {
  DelaySweepRow row;
  row.delay = delay;
  row.tdpa = tdpa;
  row.energy_pumped = -1e300;
  row.min_channel_energy = 1e300;
  double last_moving = -1.0;
  for (const DelayedSample& s : result.samples) {
    row.max_force = std::max(row.max_force, s.device_force.norm());
    row.energy_pumped = std::max(row.energy_pumped, s.device_work);
    if (s.same_epoch) row.min_channel_energy = std::min(row.min_channel_energy, s.channel_energy);
    row.master_active += s.master_pc_active ? 1.0 : 0.0;
    row.proxy_active += s.proxy_pc_active ? 1.0 : 0.0;
    if (s.time >= release_at && s.master_velocity.norm() >= 1e-3) last_moving = s.time;
  }
  const double end = result.samples.back().time;
  row.final_work = result.samples.back().device_work;
  row.settling =
      last_moving < 0.0 ? 0.0 : (end - last_moving < 0.5 ? -1.0 : last_moving - release_at);
  row.master_active /= static_cast<double>(result.samples.size());
  row.proxy_active /= static_cast<double>(result.samples.size());
  return row;
}

namespace {

void WriteRun(const std::string& path, const DelayedRunResult& r) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("--out: cannot write '" + path + "'");
  out << "t,f,v,x_m,x_r,W_M,W_P,E_channel,alpha,work\n";
  char line[320];
  for (const DelayedSample& s : r.samples) {
    std::snprintf(line, sizeof line, "%.6g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", s.time,
                  s.device_force.x(), s.master_velocity.x(), s.master_position.x(),
                  s.proxy_copy.x(), s.master_budget, s.proxy_budget, s.channel_energy,
                  s.master_damping, s.device_work);
    out << line;
  }
  if (!out) throw std::runtime_error("--out: writing '" + path + "' failed");
}

}  // namespace

std::vector<DelaySweepRow> RunDelaySweep(const SimParams& base, const core::GuidanceField& field,
                                         const DelaySweepOptions& options, const std::string& out) {
  if (base.slaves.empty())
    throw std::invalid_argument("delay-sweep: the configuration has no slave");
  SimParams params = base;
  params.slaves.front().wall.enabled = true;
  params.slaves.front().wall.stiffness = options.wall_stiffness;
  std::vector<DelaySweepRow> rows;
  for (double delay : options.delays) {
    for (bool tdpa : {false, true}) {
      const DelayedRunOptions o = DelaySweepRun(options, delay, tdpa);
      const DelayedRunResult r = RunDelayed(params, field, o);
      rows.push_back(SummariseDelayRun(r, delay, tdpa, o.hand.release_at));
      if (options.on_run_done) options.on_run_done();
      if (std::abs(delay - options.figure_delay) < 1e-12) {
        WriteRun(out + (tdpa ? "/run_on.csv" : "/run_off.csv"), r);
      }
    }
  }
  std::ofstream csv(out + "/delay_sweep.csv");
  std::ofstream md(out + "/delay_sweep.md");
  if (!csv || !md) throw std::runtime_error("--out: cannot write into '" + out + "'");
  csv << "delay_ms,tdpa,max_force,energy_pumped,final_work,settling,min_channel_energy,"
         "master_active,proxy_active\n";
  md << "# Delay sweep: a stiff wall (" << options.wall_stiffness
     << " N/m) pushed at 0.1 m/s, released after " << options.release_at
     << " s\n\nIn-process lockstep run (sim/delayed_run.hpp), one-way delay on both directions "
        "of the master-proxy channel.\n\n"
        "| one-way delay (ms) | TDPA | max force (N) | energy pumped into the hand (J) | "
        "net at end (J) | settling after release (s) | min channel energy (J) | "
        "PC active master / proxy |\n|---|---|---|---|---|---|---|---|\n";
  char line[400];
  for (const DelaySweepRow& r : rows) {
    std::snprintf(line, sizeof line, "%.0f,%d,%.6g,%.6g,%.6g,%.6g,%.6g,%.4f,%.4f\n", r.delay * 1e3,
                  r.tdpa ? 1 : 0, r.max_force, r.energy_pumped, r.final_work, r.settling,
                  r.min_channel_energy, r.master_active, r.proxy_active);
    csv << line;
    char settling[32];
    if (r.settling < 0.0) {
      std::snprintf(settling, sizeof settling, "never");
    } else {
      std::snprintf(settling, sizeof settling, "%.2f", r.settling);
    }
    std::snprintf(line, sizeof line,
                  "| %.0f | %s | %.3g | %.3g | %.3g | %s | %.3g | %.1f %% / %.1f %% |\n",
                  r.delay * 1e3, r.tdpa ? "on" : "off", r.max_force, std::max(0.0, r.energy_pumped),
                  r.final_work, settling, r.min_channel_energy, 100.0 * r.master_active,
                  100.0 * r.proxy_active);
    md << line;
  }
  if (!csv || !md) throw std::runtime_error("--out: writing into '" + out + "' failed");
  return rows;
}

}  // namespace teleop::sim
