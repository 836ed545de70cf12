// build/bench/raw_pingpong: the transport's own round trip, no engine in the loop.
//
// Two processes over the same participant, topics, QoS and transport settings as the nodes
// (teleop_dds), with the same message types:
//   raw_pingpong --role pong ...  answers every MasterState with a ForceCommand (master_seq =
//                                 the state's seq), taken by polling like proxy_node's loop;
//   raw_pingpong --role ping ...  publishes MasterState at --rate-hz on absolute deadlines like
//                                 master_node's loop, stamps each answer's arrival in the DDS
//                                 callback, and writes the same statistics as
//                                 master_node --stats-json (the LoopProbe of
//                                 rt/include/teleop/rt/loop_probe.hpp).
// teleop bench runs it next to the nodes; the ratio of the two is the cost of our nodes.
#include <teleop/rt/loop_probe.hpp>
#include <teleop/rt/realtime.hpp>

#include <teleop/dds/participant.hpp>
#include <teleop/rt/clock.hpp>
#include <teleop/rt/signals.hpp>
#include <teleop/rt/slots.hpp>

#include <CLI/CLI.hpp>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <string>

namespace {

using teleop_msgs::msg::ForceCommand;
using teleop_msgs::msg::MasterState;
namespace dds = teleop::dds;
namespace bench = teleop::bench;
namespace rt = teleop::rt;

struct Options {
  std::string role;
  teleop::dds::DdsConfig dds;
  double rate_hz = 1000.0;
  std::uint64_t cycles = 10000, warmup = 500, drain = 100;
  double duration_s = 0.0;  // > 0: give up after this long (no answer, or pong's lifetime).
  std::string stats_json;
  teleop::rt::RealtimeRequest realtime;  // --realtime: as the nodes' defaults (docs/realtime.md).
};

// The real-time options' outcome, one line each (the nodes log the same).
void Report(const char* role, const teleop::rt::RealtimeOutcome& o) {
  for (const auto& line : o.applied)
    std::fprintf(stderr, "raw_pingpong %s: real-time: %s\n", role, line.c_str());
  for (const auto& line : o.refused)
    std::fprintf(stderr, "raw_pingpong %s: real-time: %s\n", role, line.c_str());
}
const teleop::rt::RealtimeLimits& Limits() {
  static const teleop::rt::RealtimeLimits limits = teleop::rt::ReadRealtimeLimits();
  return limits;
}

bool TimeUp(const Options& o, std::int64_t start_ns, std::int64_t now_ns) {
  if (rt::StopRequested()) return true;
  return o.duration_s > 0.0 && static_cast<double>(now_ns - start_ns) * 1e-9 >= o.duration_s;
}

int RunPong(const Options& o) {
  Report("pong", teleop::rt::ApplyProcessRealtime(o.realtime, Limits()));
  dds::Participant participant(o.dds, "raw_pong");
  auto writer = participant.MakeWriter<ForceCommand>();
  auto reader = participant.MakeReader<MasterState>();  // Polled, like proxy_node.
  const std::uint32_t source_id = dds::NewSourceId();
  MasterState in;
  ForceCommand cmd;
  std::uint64_t seq = 0;
  Report("pong", teleop::rt::ApplyLoopRealtime(o.realtime, Limits()));
  const std::int64_t start = rt::MonotonicNs();
  while (!TimeUp(o, start, rt::MonotonicNs())) {
    if (!reader->WaitTake(in, 0.01)) continue;
    const std::int64_t woke = rt::MonotonicNs();
    cmd.seq(++seq);
    cmd.stamp_ns(rt::MonotonicNs());
    cmd.source_id(source_id);
    cmd.master_seq(in.seq());
    cmd.master_stamp_ns(in.stamp_ns());
    cmd.master_receive_ns(woke);  // As proxy_node: the stamps of the stage breakdown.
    cmd.force()[0] = in.position()[0];
    writer->Write(cmd);
  }
  std::fprintf(stderr, "raw_pingpong pong: answered %llu\n", static_cast<unsigned long long>(seq));
  return 0;
}

int RunPing(const Options& o) {
  struct Arrived {
    ForceCommand cmd;
    std::int64_t rx_ns = 0;
  };
  rt::SpscRing<Arrived, 64> ring;
  Report("ping", teleop::rt::ApplyProcessRealtime(o.realtime, Limits()));
  dds::Participant participant(o.dds, "raw_ping");
  auto writer = participant.MakeWriter<MasterState>();
  auto reader = participant.MakeReader<ForceCommand>([&ring](const ForceCommand& c) {
    ring.Push({c, rt::MonotonicNs()});
  });

  // The same probe as master_node --stats-json, at the same two points of the cycle.
  bench::ProbeOptions options;
  options.json_path = o.stats_json;
  options.cycles = o.cycles;
  options.warmup_cycles = o.warmup;
  options.drain_cycles = o.drain;
  bench::LoopProbe probe(options, "raw_pingpong", o.rate_hz);
  const std::int64_t period_ns = static_cast<std::int64_t>(std::llround(1e9 / o.rate_hz));
  std::uint64_t overruns = 0, seq = 0;
  bool answered = false;  // The first answer came: the loop is closed.
  const std::uint32_t source_id = dds::NewSourceId();
  MasterState msg;
  Arrived arrived;

  Report("ping", teleop::rt::ApplyLoopRealtime(o.realtime, Limits()));
  const std::int64_t start = rt::MonotonicNs();
  std::int64_t deadline = start;
  while (true) {
    const std::int64_t now = rt::MonotonicNs();
    if (TimeUp(o, start, now) || probe.Done()) break;
    probe.OnWake(now, deadline);
    while (ring.Pop(arrived)) {
      probe.OnAnswer(arrived.cmd.master_seq(), arrived.rx_ns, arrived.cmd.master_stamp_ns(),
                     arrived.cmd.master_receive_ns(), arrived.cmd.stamp_ns(), now);
      answered = true;
    }
    msg.seq(++seq);
    msg.stamp_ns(now);
    msg.source_id(source_id);
    msg.position()[0] = 1e-3 * static_cast<double>(seq % 1000);
    probe.OnPublish(seq, answered, overruns);
    writer->Write(msg);
    if (rt::WaitForNextPeriod(deadline, period_ns)) ++overruns;
  }
  std::string summary;
  const bool written = probe.Finish(overruns, summary);
  const auto rt = probe.round_trips().round_trips().Summarise();
  std::fprintf(stderr,
               "raw_pingpong ping: %llu cycles, round trip p50 %lld us p99 %lld us, %llu lost\n",
               static_cast<unsigned long long>(probe.report().cycles),
               static_cast<long long>(rt.p50 / 1000), static_cast<long long>(rt.p99 / 1000),
               static_cast<unsigned long long>(probe.round_trips().lost()));
  if (!written) {
    std::fprintf(stderr, "raw_pingpong: cannot write %s\n", o.stats_json.c_str());
    return 1;
  }
  return probe.report().complete ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Raw Fast DDS ping-pong with the nodes' types, QoS and transports (no engine)",
               "raw_pingpong"};
  Options o;
  app.add_option("--role", o.role, "ping (measures) or pong (answers)")
      ->required()
      ->check(CLI::IsMember({"ping", "pong"}));
  app.add_option("-d,--domain", o.dds.domain, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("-n,--namespace", o.dds.name_space, "Topic namespace after rt/");
  bool shared_memory = false;
  app.add_flag("--shared-memory", shared_memory,
               "add the shared-memory transport (as dds.udp_only: false; default UDPv4 only)");
  // Accepted for old scripts: UDPv4 only is the default.
  app.add_flag("--udp-only", o.dds.udp_only, "UDPv4 over loopback only (the default)")
      ->excludes("--shared-memory");
  // A finite number in (min, max] (CLI11's PositiveNumber and NonNegativeNumber let NaN through).
  auto finite = [](double min, double max, bool min_open) {
    return CLI::Validator(
        [=](std::string& input) -> std::string {
          double value = 0.0;
          const bool ok = CLI::detail::lexical_cast(input, value) && std::isfinite(value) &&
                          (min_open ? value > min : value >= min) && value <= max;
          return ok ? std::string() : "expected a finite number in range, found " + input;
        },
        "FINITE");
  };
  app.add_option("--rate-hz", o.rate_hz, "Ping rate, Hz")->check(finite(0.0, 10000.0, true));
  app.add_option("--cycles", o.cycles, "Measured cycles")->check(CLI::PositiveNumber);
  app.add_option("--warmup", o.warmup, "Cycles after the first answer before measuring");
  app.add_option("--drain", o.drain, "Cycles after the measured ones to collect answers");
  app.add_option("--duration", o.duration_s, "Give up after this many seconds (0: never)")
      ->check(finite(0.0, 1e6, false));
  app.add_option("--stats-json", o.stats_json, "Ping: write the statistics here");
  app.add_flag("--realtime", o.realtime.enabled,
               "SCHED_FIFO 80 for the loop, 70 for the DDS threads, mlockall (the nodes' "
               "realtime defaults)");
  CLI11_PARSE(app, argc, argv);
  o.realtime.loop_priority = 80;
  o.realtime.dds_priority = 70;
  o.realtime.lock_memory = true;
  o.dds.udp_only = !shared_memory;
  const std::string ns_problem = teleop::dds::CheckNamespace(o.dds.name_space);
  if (!ns_problem.empty()) {
    std::fprintf(stderr, "raw_pingpong: --namespace '%s': %s\n", o.dds.name_space.c_str(),
                 ns_problem.c_str());
    return 2;
  }
  rt::InstallStopHandlers();
  try {
    teleop::dds::CheckRealtimeTypes();
    return o.role == "ping" ? RunPing(o) : RunPong(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "raw_pingpong: %s\n", e.what());
    return 1;
  }
}
