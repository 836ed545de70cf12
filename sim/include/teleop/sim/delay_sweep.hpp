#pragma once
// The delay sweep of issue 13 (`teleop sim delay-sweep`): the stiff-wall push of the delayed
// lockstep run at one-way delays from 1 to 200 ms, with and without TDPA.

#include <teleop/sim/delayed_run.hpp>

#include <functional>
#include <string>
#include <vector>

namespace teleop::sim {

struct DelaySweepOptions {
  std::vector<double> delays = {0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2};  ///< s.
  double wall_stiffness = 20000.0;  ///< N/m, at the slave.
  double release_at = 5.0;          ///< s after the push starts: the hand lets go.
  double tail = 3.0;                ///< s simulated after release.
  double figure_delay = 0.1;        ///< s: the run written in full for the figure.
  /// Called after each run (2 per delay: TDPA off, on), for progress; may be empty.
  std::function<void()> on_run_done;
};

/// One row of the sweep.
struct DelaySweepRow {
  double delay = 0.0;  ///< s, one-way.
  bool tdpa = false;
  double max_force = 0.0;           ///< Largest |f| rendered on the master, N.
  double energy_pumped = 0.0;       ///< Largest net work of the device on the hand, J (<= 0: none).
  double final_work = 0.0;          ///< Net work of the device on the hand at the end, J.
  double settling = 0.0;            ///< s after release until |v_m| < 1 mm/s for good; < 0: never.
  double min_channel_energy = 0.0;  ///< J (observed, same epoch).
  double master_active = 0.0;       ///< Share of samples with the master controller active.
  double proxy_active = 0.0;
};

/// The options of one sweep run (wall push along x, 25 mm at 0.1 m/s, then release).
DelayedRunOptions DelaySweepRun(const DelaySweepOptions& options, double delay, bool tdpa);
/// The summary of one run.
DelaySweepRow SummariseDelayRun(const DelayedRunResult& result, double delay, bool tdpa,
                                double release_at);

/// Runs the sweep on `params` and `field` (the first slave, its wall on with the options'
/// stiffness) and writes into `out`:
/// delay_sweep.md (table), delay_sweep.csv, and run_on.csv / run_off.csv (the figure run:
/// t, f, v, x_m, x_r, W_M, W_P, E_channel, alpha). Returns the rows. Throws on I/O errors.
std::vector<DelaySweepRow> RunDelaySweep(const SimParams& params, const core::GuidanceField& field,
                                         const DelaySweepOptions& options, const std::string& out);

}  // namespace teleop::sim
