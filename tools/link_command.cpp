// `teleop link set|status`: changes and shows a running link emulator (link_node, docs/link.md)
// through rt/<ns>/teleop/link/command and link/state.
#include "cli_checks.hpp"
#include "commands.hpp"
#include "dds_options.hpp"

#include <teleop/dds/participant.hpp>
#include <teleop/link_node/wire.hpp>
#include <teleop/rt/clock.hpp>

#include <chrono>
#include <ctime>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

namespace teleop::tools {

namespace {

using teleop_msgs::msg::LinkCommand;
using teleop_msgs::msg::LinkState;

/// What `teleop link set` was given (unset: unchanged).
struct SetOptions {
  std::uint32_t link_id = 0;
  std::string direction = "both";
  std::optional<double> delay_ms, jitter_ms, loss, burst_length, duplicate, bandwidth, queue_bytes;
  std::optional<std::string> jitter, loss_model, reorder;
  double timeout_s = 10.0;
};

/// CLOCK_REALTIME ns: a revision that grows across CLI runs, also from another host.
std::uint64_t NewRevision() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ULL +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

LinkCommand MakeCommand(const SetOptions& o) {
  using namespace link_node;
  LinkCommand c;
  c.revision(NewRevision());
  c.stamp_ns(rt::MonotonicNs());
  c.link_id(o.link_id);
  c.directions(o.direction == "a_to_b" ? kAToB : o.direction == "b_to_a" ? kBToA : kAToB | kBToA);
  std::uint32_t f = 0;
  if (o.delay_ms) {
    f |= LinkField::kDelay;
    c.delay(*o.delay_ms * 1e-3);
  }
  if (o.jitter_ms) {
    f |= LinkField::kJitter;
    c.jitter(*o.jitter_ms * 1e-3);
  }
  if (o.jitter) {
    link::JitterKind kind{};
    link::ParseJitterKind(*o.jitter, kind);
    f |= LinkField::kJitterKind;
    c.jitter_kind(static_cast<std::uint8_t>(kind));
  }
  if (o.loss) {
    f |= LinkField::kLoss;
    c.loss(*o.loss);
  }
  if (o.loss_model) {
    link::LossModel model{};
    link::ParseLossModel(*o.loss_model, model);
    f |= LinkField::kLossModel;
    c.loss_model(static_cast<std::uint8_t>(model));
  }
  if (o.burst_length) {
    f |= LinkField::kBurstLength;
    c.burst_length(*o.burst_length);
  }
  if (o.reorder) {
    f |= LinkField::kReorder;
    c.reorder(*o.reorder == "on");
  }
  if (o.duplicate) {
    f |= LinkField::kDuplicate;
    c.duplicate(*o.duplicate);
  }
  if (o.bandwidth) {
    f |= LinkField::kBandwidth;
    c.bandwidth(*o.bandwidth);
  }
  if (o.queue_bytes) {
    f |= LinkField::kQueueBytes;
    c.queue_bytes(*o.queue_bytes);
  }
  c.fields(f);
  return c;
}

/// Joins, waits for the first LinkState (of `link_id`, 0: any) and, with a command, publishes it
/// and waits for the LinkState that reports it. Prints the state; exit code.
int Exchange(const config::DdsConfig& dds_cfg, const std::optional<LinkCommand>& command,
             std::uint32_t link_id, double timeout_s) {
  dds::Participant participant(dds_cfg, "teleop_cli");
  std::mutex mutex;
  std::optional<LinkState> latest;
  auto reader = participant.MakeReader<LinkState>([&](const LinkState& s) {
    if (link_id != 0 && s.link_id() != link_id) return;
    std::lock_guard<std::mutex> lock(mutex);
    latest = s;
  });
  std::unique_ptr<dds::Writer<LinkCommand>> writer;
  if (command) writer = participant.MakeWriter<LinkCommand>();
  const std::int64_t until = rt::MonotonicNs() + static_cast<std::int64_t>(timeout_s * 1e9);
  bool written = false;
  for (;;) {
    std::optional<LinkState> s;
    {
      std::lock_guard<std::mutex> lock(mutex);
      s = latest;
    }
    if (s && !command) {
      std::cout << link_node::Describe(*s) << "\n";
      return 0;
    }
    if (s && command && !written && writer->MatchedReaders() > 0) {
      writer->Write(*command);
      written = true;
    }
    if (s && written && s->last_command_revision() == command->revision()) {
      std::cout << link_node::Describe(*s) << "\n";
      if (!s->last_command_ok()) {
        std::cerr << "teleop link set: refused by link_node " << s->link_id()
                  << " (the resulting parameters fail validation: its log names the key); "
                     "nothing changed\n";
        return 1;
      }
      std::cerr << "teleop link set: in force on link " << s->link_id() << "\n";
      return 0;
    }
    if (rt::MonotonicNs() > until) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::cerr << "teleop link: no link_node" << (link_id ? " " + std::to_string(link_id) : "")
            << (command ? " confirmed the command" : " answered") << " within " << timeout_s
            << " s on " << Describe(dds_cfg)
            << ": is one running (link.enabled, or build/bin/link_node)?"
            << (dds_cfg.security_dir.empty()
                    ? ""
                    : " (secure: it needs the keystore's link identity, `teleop keys create "
                      "--link`)")
            << "\n";
  return 1;
}

}  // namespace

void RegisterLinkCommands(CLI::App& app, int& exit_code) {
  auto* link = app.add_subcommand("link", "Change or show a running link emulator (docs/link.md)");
  link->require_subcommand(1);
  {
    auto* cmd = link->add_subcommand(
        "set", "Change the impairment of a running link_node; options not given keep their value");
    auto o = std::make_shared<SetOptions>();
    auto options = std::make_shared<DdsOptions>();
    cmd->add_option("--link-id", o->link_id, "The link addressed (link.id; 0: every link)");
    cmd->add_option("--direction", o->direction, "a_to_b (master -> proxy), b_to_a, or both")
        ->check(CLI::IsMember({"both", "a_to_b", "b_to_a"}));
    cmd->add_option("--delay-ms", o->delay_ms, "One-way delay, ms")->check(Finite(0, 60000, "ms"));
    cmd->add_option("--jitter-ms", o->jitter_ms, "Jitter: uniform half-width or normal sigma, ms")
        ->check(Finite(0, 60000, "ms"));
    cmd->add_option("--jitter", o->jitter, "Jitter distribution")
        ->check(CLI::IsMember({"uniform", "normal"}));
    cmd->add_option("--loss", o->loss, "Stationary loss rate of the streams")
        ->check(Finite(0, 1, ""));
    cmd->add_option("--loss-model", o->loss_model, "independent or gilbert_elliott (bursts)")
        ->check(CLI::IsMember({"independent", "gilbert_elliott"}));
    cmd->add_option("--burst-length", o->burst_length, "gilbert_elliott: mean burst, samples")
        ->check(Finite(1, 1e6, "samples"));
    cmd->add_option("--reorder", o->reorder, "on: jitter may reorder samples; off: never")
        ->check(CLI::IsMember({"on", "off"}));
    cmd->add_option("--duplicate", o->duplicate, "Probability of a second copy")
        ->check(Finite(0, 1, ""));
    cmd->add_option("--bandwidth", o->bandwidth, "Bytes/s, 0: unlimited")
        ->check(Finite(0, 1e12, "bytes/s"));
    cmd->add_option("--queue-bytes", o->queue_bytes, "Tail-drop limit of the bandwidth queue")
        ->check(Finite(0, 1e12, "bytes", true));
    cmd->add_option("--timeout", o->timeout_s, "Give up after this many seconds")
        ->check(Duration(true));
    options->Add(cmd, true);
    cmd->callback([o, options, &exit_code] {
      const LinkCommand c = MakeCommand(*o);
      if (c.fields() == 0) {
        throw config::ConfigError(
            "link set: expected at least one of --delay-ms, --jitter-ms, --jitter, --loss, "
            "--loss-model, --burst-length, --reorder, --duplicate, --bandwidth, --queue-bytes, "
            "found none");
      }
      exit_code = Exchange(options->Resolve(), c, o->link_id, o->timeout_s);
    });
  }
  {
    auto* cmd = link->add_subcommand("status", "Print a link_node's parameters and statistics");
    auto link_id = std::make_shared<std::uint32_t>(0);
    auto timeout = std::make_shared<double>(10.0);
    auto options = std::make_shared<DdsOptions>();
    cmd->add_option("--link-id", *link_id, "The link shown (0: the first that answers)");
    cmd->add_option("--timeout", *timeout, "Give up after this many seconds")
        ->check(Duration(true));
    options->Add(cmd, true);
    cmd->callback([=, &exit_code] {
      exit_code = Exchange(options->Resolve(), std::nullopt, *link_id, *timeout);
    });
  }
}

}  // namespace teleop::tools
