#pragma once
// The monitor of `teleop launch` and `teleop status`: subscribes to every stream and counts
// rates, round trips, speed error, slave states; the status line, the report and --record-csv.
// Not real-time: its listeners take a mutex and may allocate (the rows of --record-csv).

#include "round_trip_stages.hpp"

#include <teleop/config/config.hpp>
#include <teleop/dds/convert.hpp>
#include <teleop/dds/participant.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace teleop::tools {

/// "[x, y, z]" with 5 decimals.
inline std::string Vec(const std::array<double, 3>& a) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "[%.5f, %.5f, %.5f]", a[0], a[1], a[2]);
  return buf;
}

namespace monitor_detail {
using namespace teleop_msgs::msg;
struct TopicStats {
  std::uint64_t count = 0, window = 0;
  std::uint32_t sources = 0;  // Last source id seen.
};

/// Per slave id (the launch starts one slave_node per `slaves` entry).
struct SlaveStats {
  std::uint64_t count = 0, window = 0;
  SlaveState last;
  double max_contact = 0.0;   // Largest |contact force|, N.
  std::uint64_t limited = 0;  // Samples with a limit flag.
  // The proxy's side of this slave's channel (ProxyState, one slave per state in turn).
  bool have_proxy_side = false;
  double proxy_budget = 0.0, proxy_damping = 0.0, proxy_dissipated = 0.0, proxy_share = 0.0;
  std::uint32_t proxy_epoch = 0;
};

/// Samples kept for --record-csv (teleop launch): one row per sample received.
struct CsvRow {
  std::int64_t stamp_ns;
  char node;  // 'm' master, 'p' proxy, 's' slave.
  std::uint32_t id;
  std::array<double, 3> p, f, g;
  int status;
  unsigned flags;
};

/// "offset S s, delay D ms, uncertainty U ms" of a clock estimate on the wire, or "no estimate".
inline std::string ClockText(std::uint32_t about, long long offset_ns, long long delay_ns,
                             long long uncertainty_ns) {
  if (about == 0 || uncertainty_ns < 0) return "no estimate";
  char text[160];
  std::snprintf(text, sizeof(text), "offset %.6f s, one-way delay %.3f ms, uncertainty %.3f ms",
                static_cast<double>(offset_ns) * 1e-9, static_cast<double>(delay_ns) * 1e-6,
                static_cast<double>(uncertainty_ns) * 1e-6);
  return text;
}

class Monitor {
 public:
  explicit Monitor(dds::Participant& p, bool record = false) : record_(record) {
    master_ = p.MakeReader<MasterState>([this](const MasterState& m) {
      std::lock_guard<std::mutex> lock(mutex_);
      Count(master_stats_, m.source_id());
      last_master_ = m;
      have_master_ = true;
      stages_.OnMaster(m);
      if (m.round_trip_ns() > 0 &&
          m.status() == static_cast<std::uint8_t>(dds::MasterStatus::kCommanded)) {
        const double rt = static_cast<double>(m.round_trip_ns()) * 1e-6;
        latency_sum_ms_ += rt;
        ++latency_n_;
        latency_max_ms_ = std::max(latency_max_ms_, rt);
        window_latency_sum_ += rt;
        ++window_latency_n_;
      }
      max_applied_ = std::max(max_applied_, dds::ToVec3(m.applied_force()).norm());
      max_master_damping_ = std::max(max_master_damping_, m.passivity_damping());
      if (record_) {
        rows_.push_back({m.stamp_ns(), 'm', 0, m.position(), m.applied_force(), m.velocity(),
                         m.status(), m.buttons()});
      }
    });
    command_ = p.MakeReader<ForceCommand>([this](const ForceCommand& c) {
      std::lock_guard<std::mutex> lock(mutex_);
      Count(command_stats_, c.source_id());
      stages_.OnCommand(c);
    });
    proxy_ = p.MakeReader<ProxyState>([this](const ProxyState& s) {
      std::lock_guard<std::mutex> lock(mutex_);
      Count(proxy_stats_, s.source_id());
      last_proxy_ = s;
      min_guidance_tank_ = std::min(min_guidance_tank_, s.guidance_tank_energy());
      if (s.guidance_tank_scale() < 1.0) ++tank_limited_;
      have_proxy_ = true;
      if (s.energy_slave_id() != 0) {
        SlaveStats& slave = slaves_[s.energy_slave_id()];
        slave.have_proxy_side = true;
        slave.proxy_budget = s.slave_passivity_budget();
        slave.proxy_damping = s.slave_passivity_damping();
        slave.proxy_dissipated = s.slave_passivity_dissipated();
        slave.proxy_share = s.slave_passivity_active_share();
        slave.proxy_epoch = s.slave_energy_epoch();
      }
      if (s.status() == static_cast<std::uint8_t>(dds::ProxyStatus::kTracking)) {
        const double error = dds::ToVec3(s.velocity()).norm() - s.v_d();
        speed_error_sum_ += std::abs(error);
        ++speed_error_n_;
        window_speed_error_ = error;
      }
      if (record_) {
        rows_.push_back({s.stamp_ns(), 'p', 0, s.position(), s.force_on_master(), s.slave_force(),
                         s.status(), s.master_buttons()});
      }
    });
    slave_ = p.MakeReader<SlaveState>([this](const SlaveState& s) {
      std::lock_guard<std::mutex> lock(mutex_);
      Count(slave_stats_, s.source_id());
      SlaveStats& stats = slaves_[s.slave_id()];
      ++stats.count;
      ++stats.window;
      stats.last = s;
      stats.max_contact = std::max(stats.max_contact, dds::ToVec3(s.contact_force()).norm());
      const unsigned limits = dds::SlaveFlags::kPositionLimited | dds::SlaveFlags::kSpeedLimited |
                              dds::SlaveFlags::kForceLimited;
      if ((s.flags() & limits) != 0) ++stats.limited;
      if (record_) {
        rows_.push_back({s.stamp_ns(), 's', s.slave_id(), s.position(), s.contact_force(),
                         s.target(), s.status(), s.flags()});
      }
    });
  }
  ~Monitor() {
    slave_.reset();
    proxy_.reset();
    command_.reset();
    master_.reset();
  }

  /// One status line; resets the window counters. `window_s`: time since the previous call.
  std::string StatusLine(double window_s) {
    std::lock_guard<std::mutex> lock(mutex_);
    char line[512];
    const double rate_m = master_stats_.window / window_s,
                 rate_c = command_stats_.window / window_s;
    const double rate_p = proxy_stats_.window / window_s, rate_s = slave_stats_.window / window_s;
    const double rt = window_latency_n_ > 0 ? window_latency_sum_ / window_latency_n_ : NAN;
    core::FixtureKind kind = core::FixtureKind::kPassive;
    const bool known = have_proxy_ && dds::FixtureFromCode(last_proxy_.fixture(), kind);
    std::snprintf(
        line, sizeof line,
        "master %4.0f Hz  cmd %4.0f Hz  proxy %4.0f Hz  slave %4.0f Hz | rtt %5.2f ms | "
        "%s%s | %s | speed err %+6.3f m/s | |f| %.3f N",
        rate_m, rate_c, rate_p, rate_s, rt, known ? std::string(core::ToString(kind)).c_str() : "-",
        known ? (last_proxy_.speed_guidance() ? "+speed" : "") : "",
        have_master_ ? dds::ToString(static_cast<dds::MasterStatus>(last_master_.status()))
                     : "no master",
        window_speed_error_, have_master_ ? dds::ToVec3(last_master_.applied_force()).norm() : 0.0);
    std::string text = line;
    if (!slaves_.empty()) {
      text += " | slaves";
      for (auto& [id, stats] : slaves_) {
        std::snprintf(line, sizeof line, " %u:%s %.0f Hz |fc| %.2f N", id,
                      dds::ToString(static_cast<dds::SlaveStatus>(stats.last.status())),
                      stats.window / window_s, dds::ToVec3(stats.last.contact_force()).norm());
        text += line;
        // Passivity of its channel (docs/passivity.md): the slave's budget and drift, the
        // proxy's budget and damping on its force.
        std::snprintf(line, sizeof line, " W_S %.3f mJ drift %.2f mm W_PS %.3f mJ alpha %.1f%s",
                      1e3 * stats.last.passivity_budget(), 1e3 * stats.last.passivity_drift(),
                      1e3 * stats.proxy_budget, stats.proxy_damping,
                      stats.last.passivity_alarm() ? " PASSIVITY ALARM (slave)" : "");
        text += line;
        stats.window = 0;
      }
    }
    if (have_master_) {
      // Time-domain passivity of the master channel (docs/passivity.md).
      std::snprintf(line, sizeof line, " | W_M %.3f mJ alpha %.1f PC %.0f%%%s",
                    1e3 * last_master_.passivity_budget(), last_master_.passivity_damping(),
                    100.0 * last_master_.passivity_active_duty(),
                    last_master_.passivity_alarm() ? " PASSIVITY ALARM (master)" : "");
      text += line;
    }
    if (have_proxy_) {
      std::snprintf(line, sizeof line, " | W_P %.3f mJ drift %.2f mm%s",
                    1e3 * last_proxy_.passivity_budget(), 1e3 * last_proxy_.passivity_drift(),
                    last_proxy_.passivity_alarm() ? " PASSIVITY ALARM (proxy)" : "");
      text += line;
    }
    if (have_proxy_ && last_proxy_.slaves_passivity_alarm()) {
      text += " PASSIVITY ALARM (proxy, slave channels)";
    }
    if (have_proxy_ && last_proxy_.slaves_lost() > 0) {
      text += " | " + std::to_string(last_proxy_.slaves_lost()) + " slave(s) LOST";
    }
    master_stats_.window = command_stats_.window = proxy_stats_.window = slave_stats_.window = 0;
    window_latency_sum_ = 0.0;
    window_latency_n_ = 0;
    return text;
  }

  std::string Report(double elapsed_s) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::ostringstream out;
    auto rate = [&](const TopicStats& s) { return elapsed_s > 0 ? s.count / elapsed_s : 0.0; };
    out << "report over " << elapsed_s << " s:\n";
    out << "  samples (mean rate): master/state " << master_stats_.count << " ("
        << rate(master_stats_) << " Hz), master/force_command " << command_stats_.count << " ("
        << rate(command_stats_) << " Hz), proxy/state " << proxy_stats_.count << " ("
        << rate(proxy_stats_) << " Hz), slave/state " << slave_stats_.count << " ("
        << rate(slave_stats_) << " Hz)\n";
    out << "  round trip master->proxy->master: mean "
        << (latency_n_ ? latency_sum_ms_ / latency_n_ : NAN) << " ms, max " << latency_max_ms_
        << " ms\n";
    out << stages_.Report();
    out << "  mean |speed error| " << (speed_error_n_ ? speed_error_sum_ / speed_error_n_ : NAN)
        << " m/s, max |applied force| " << max_applied_ << " N\n";
    if (have_master_) {
      out << "  master: accepted " << last_master_.commands_accepted() << ", rejected non-finite "
          << last_master_.rejected_non_finite() << " out-of-order "
          << last_master_.rejected_out_of_order() << " stale " << last_master_.rejected_stale()
          << " foreign " << last_master_.rejected_foreign() << ", watchdog trips "
          << last_master_.watchdog_trips() << "\n";
      out << "  master passivity: budget W_M " << last_master_.passivity_budget()
          << " J, energy in " << last_master_.energy_in() + last_master_.energy_reserve()
          << " J out " << last_master_.energy_out() << " J (epoch " << last_master_.energy_epoch()
          << ", " << last_master_.energy_epochs() << " started), dissipated by the controller "
          << last_master_.passivity_dissipated() << " J, controller duty "
          << last_master_.passivity_active_duty() << ", max damping " << max_master_damping_
          << " N s/m, alarm " << (last_master_.passivity_alarm() ? "ON" : "off") << " (raised "
          << last_master_.passivity_alarms() << "x), packets rejected "
          << last_master_.energy_rejected_invalid() << " invalid "
          << last_master_.energy_rejected_decreasing() << " decreasing\n";
    }
    if (have_proxy_) {
      out << "  proxy passivity: budget W_P " << last_proxy_.passivity_budget() << " J, energy in "
          << last_proxy_.energy_in() << " J out " << last_proxy_.energy_out() << " J (epoch "
          << last_proxy_.energy_epoch() << ", " << last_proxy_.energy_epochs()
          << " started), drift " << last_proxy_.passivity_drift() << " m, controller duty "
          << last_proxy_.passivity_active_duty() << ", alarm "
          << (last_proxy_.passivity_alarm() ? "ON" : "off") << " (raised "
          << last_proxy_.passivity_alarms() << "x), packets rejected "
          << last_proxy_.energy_rejected_invalid() << " invalid "
          << last_proxy_.energy_rejected_decreasing() << " decreasing\n";
      out << "  guidance tank: " << last_proxy_.guidance_tank_energy() << " J left, lowest "
          << min_guidance_tank_ << " J, fixture scaled by the tank in " << tank_limited_
          << " proxy states\n";
    }
    // Clocks (docs/dds.md "Clocks"): each link's estimate as the estimating node publishes it.
    if (have_master_) {
      out << "  clock master<-proxy: "
          << ClockText(last_master_.clock_source_id(), last_master_.clock_offset_ns(),
                       last_master_.clock_delay_ns(), last_master_.clock_uncertainty_ns())
          << " (proxy's clock minus the master's), commands stale by age "
          << last_master_.rejected_stale() << "\n";
    }
    if (have_proxy_) {
      out << "  proxy: samples stale by age: master " << last_proxy_.master_stale() << ", slaves "
          << last_proxy_.slaves_stale() << "\n";
    }
    for (const auto& [id, stats] : slaves_) {
      const SlaveState& l = stats.last;
      out << "  clock slave " << id << "<-proxy: "
          << ClockText(l.proxy_source_id(), l.clock_offset_ns(), l.clock_delay_ns(),
                       l.clock_uncertainty_ns())
          << " (proxy's clock minus the slave's), proxy samples stale by age " << l.proxy_stale()
          << "\n";
    }
    if (have_proxy_) {
      out << "  proxy: master resets " << last_proxy_.master_resets() << ", fixture revision "
          << last_proxy_.fixture_revision() << ", trajectory revision "
          << last_proxy_.trajectory_revision() << ", slaves active "
          << static_cast<int>(last_proxy_.slaves_active()) << " lost "
          << static_cast<int>(last_proxy_.slaves_lost()) << " (losses "
          << last_proxy_.slave_losses() << ", rejected samples " << last_proxy_.slaves_rejected()
          << "), force of the slaves on the proxy " << Vec(last_proxy_.slave_force()) << " N\n";
    }
    for (const auto& [id, stats] : slaves_) {
      const SlaveState& l = stats.last;
      out << "  slave " << id << ": " << stats.count << " samples (" << rate(SlaveAsTopic(stats))
          << " Hz), status " << dds::ToString(static_cast<dds::SlaveStatus>(l.status()))
          << ", scale " << Vec(l.scale()) << ", position " << Vec(l.position()) << " m, contact "
          << Vec(l.contact_force()) << " N (max |f| " << stats.max_contact << " N), force on proxy "
          << Vec(l.force_on_proxy()) << " N, samples at a limit " << stats.limited << "\n";
      out << "  slave " << id << " passivity: budget W_S " << l.passivity_budget()
          << " J, energy in " << l.energy_in() + l.energy_reserve() << " J out " << l.energy_out()
          << " J (epoch " << l.energy_epoch() << ", " << l.energy_epochs() << " started), drift "
          << l.passivity_drift() << " m, controller duty " << l.passivity_active_duty()
          << ", alarm " << (l.passivity_alarm() ? "ON" : "off") << " (raised "
          << l.passivity_alarms() << "x), packets rejected " << l.energy_rejected_invalid()
          << " invalid " << l.energy_rejected_decreasing()
          << " decreasing; proxy's side: " << (stats.have_proxy_side ? "" : "(not reported) ")
          << "budget " << stats.proxy_budget << " J (epoch " << stats.proxy_epoch << "), damping "
          << stats.proxy_damping << " N s/m, dissipated " << stats.proxy_dissipated
          << " J, active in " << stats.proxy_share << " of the steps\n";
    }
    if (have_proxy_) {
      out << "  proxy passivity of the slave channels: controller duty "
          << last_proxy_.slaves_passivity_active_duty() << ", alarm "
          << (last_proxy_.slaves_passivity_alarm() ? "ON" : "off") << " (raised "
          << last_proxy_.slaves_passivity_alarms() << "x); epochs proposed on fixture switch "
          << last_proxy_.fixture_epochs() << ", on clutch release " << last_proxy_.clutch_epochs()
          << "\n";
    }
    return out.str();
  }

  std::uint64_t MasterCount() {
    std::lock_guard<std::mutex> lock(mutex_);
    return master_stats_.count;
  }
  /// True once every slave in `ids` published a state saying it hears the proxy.
  bool SlavesHearProxy(const std::vector<config::SlaveConfig>& ids) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const config::SlaveConfig& slave : ids) {
      auto it = slaves_.find(static_cast<std::uint32_t>(slave.id));
      if (it == slaves_.end() || it->second.last.proxy_seq() == 0) return false;
    }
    return true;
  }
  /// Slave ids heard so far.
  std::vector<std::uint32_t> SlaveIds() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::uint32_t> ids;
    for (const auto& entry : slaves_) ids.push_back(entry.first);
    return ids;
  }

  /// Writes the recorded samples (--record-csv), times relative to `start_ns`. Columns:
  /// t_s, node (master | proxy | slave), id (slave id, 0 otherwise), then three vectors whose
  /// meaning depends on the node (docs/slave.md): master: position, applied force, velocity;
  /// proxy: x_p, force on the master f_cm, slaves' force on the proxy; slave: position, contact
  /// force, target. Then status and flags (master: buttons; proxy: forwarded buttons).
  std::size_t WriteCsv(const std::string& path, std::int64_t start_ns) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<CsvRow> rows = rows_;
    std::stable_sort(rows.begin(), rows.end(),
                     [](const CsvRow& a, const CsvRow& b) { return a.stamp_ns < b.stamp_ns; });
    std::ofstream file(path);
    if (!file) throw std::runtime_error("--record-csv: cannot write " + path);
    file << "t_s,node,id,px,py,pz,fx,fy,fz,gx,gy,gz,status,flags\n";
    char line[512];
    for (const CsvRow& r : rows) {
      const char* node = r.node == 'm' ? "master" : r.node == 'p' ? "proxy" : "slave";
      std::snprintf(line, sizeof line,
                    "%.6f,%s,%u,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%d,%u\n",
                    static_cast<double>(r.stamp_ns - start_ns) * 1e-9, node, r.id, r.p[0], r.p[1],
                    r.p[2], r.f[0], r.f[1], r.f[2], r.g[0], r.g[1], r.g[2], r.status, r.flags);
      file << line;
    }
    if (!file) throw std::runtime_error("--record-csv: writing " + path + " failed");
    return rows.size();
  }

 private:
  static TopicStats SlaveAsTopic(const SlaveStats& s) {
    TopicStats t;
    t.count = s.count;
    return t;
  }
  static void Count(TopicStats& s, std::uint32_t source) {
    ++s.count;
    ++s.window;
    s.sources = source;
  }
  std::mutex mutex_;
  TopicStats master_stats_, command_stats_, proxy_stats_, slave_stats_;
  MasterState last_master_;
  ProxyState last_proxy_;
  bool have_master_ = false, have_proxy_ = false;
  double latency_sum_ms_ = 0.0, latency_max_ms_ = 0.0, window_latency_sum_ = 0.0;
  std::uint64_t latency_n_ = 0, window_latency_n_ = 0;
  double speed_error_sum_ = 0.0, window_speed_error_ = NAN, max_applied_ = 0.0;
  double max_master_damping_ = 0.0;      // N s/m, largest passivity damping seen.
  double min_guidance_tank_ = INFINITY;  // J, lowest guidance tank energy seen.
  std::uint64_t tank_limited_ = 0;       // Proxy states with the fixture scaled by the tank.
  std::uint64_t speed_error_n_ = 0;
  bool record_ = false;
  std::vector<CsvRow> rows_;
  RoundTripStages stages_;  // The launch report's round trip by stage.
  std::map<std::uint32_t, SlaveStats> slaves_;
  std::unique_ptr<dds::Reader<MasterState>> master_;
  std::unique_ptr<dds::Reader<ForceCommand>> command_;
  std::unique_ptr<dds::Reader<ProxyState>> proxy_;
  std::unique_ptr<dds::Reader<SlaveState>> slave_;
};
}  // namespace monitor_detail

using monitor_detail::Monitor;

}  // namespace teleop::tools
