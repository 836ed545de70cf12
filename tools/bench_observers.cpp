// `teleop bench --sections observers` (docs/benchmarks.md): the round trip of master_node +
// proxy_node with and without the observers of issue 14 beside them, alternating in the same run:
// `teleop view` with a connected Foxglove client subscribed to every channel (the page's frame
// and every CDR topic), and `teleop record --mcap` of every topic. The observers only read the
// 1 kHz streams (best effort), so the round trip should not move; the row says whether it does.
#include "bench.hpp"

#include <teleop/rt/process.hpp>
#if TELEOP_WITH_VIEW
#include <teleop/webview/client.hpp>
#endif

#include <signal.h>
#include <unistd.h>

#include <fstream>
#include <iostream>
#include <regex>
#include <thread>

namespace teleop::tools::benchmarks {

struct Observers {
  std::unique_ptr<rt::ChildProcess> view, record;
  fs::path record_log, mcap;
  int port = 0;
#if TELEOP_WITH_VIEW
  std::unique_ptr<webview::SubscribingClient> client;
#endif
  std::string error;
};

std::shared_ptr<Observers> StartObservers(Settings& s, const std::string& tag,
                                          const fs::path& config) {
  auto o = std::make_shared<Observers>();
#if TELEOP_WITH_VIEW
  const std::string teleop = s.bin_dir + "/teleop";
  o->port = 20000 + static_cast<int>((getpid() * 7 + s.run_counter) % 20000);
  o->view = std::make_unique<rt::ChildProcess>(
      teleop,
      std::vector<std::string>{"view", "--config", config.string(), "--insecure", "--port",
                               std::to_string(o->port)},
      s.raw / (tag + "_view.log"));
  o->mcap = s.raw / (tag + ".mcap");
  o->record_log = s.raw / (tag + "_record.log");
  o->record = std::make_unique<rt::ChildProcess>(
      teleop,
      std::vector<std::string>{"record", "--mcap", o->mcap.string(), "--config", config.string(),
                               "--insecure"},
      o->record_log);
  o->client =
      std::make_unique<webview::SubscribingClient>("ws://127.0.0.1:" + std::to_string(o->port));
  if (!o->client->Start(15.0, o->error)) o->client.reset();
#else
  (void)s;
  (void)tag;
  (void)config;
  o->error = "teleop view is not built (libwebsocketpp-dev missing)";
#endif
  return o;
}

json StopObservers(Observers& o) {
  json j;
  if (!o.error.empty()) j["error"] = o.error;
#if TELEOP_WITH_VIEW
  if (o.client) {
    const webview::ClientCounts c = o.client->Counts();
    j["client"] = {{"connected", c.connected},
                   {"channels", c.channels},
                   {"frames", c.frames},
                   {"bytes", c.bytes}};
    o.client->Stop();
  }
#endif
  if (o.record) {
    o.record->Stop(SIGINT, 10.0);
    const std::string log = ReadText(o.record_log);
    std::smatch m;
    if (std::regex_search(log, m, std::regex("teleop record: (\\d+) messages in (\\d+) chunks")))
      j["recorder"] = {{"messages", std::stoull(m[1])}, {"chunks", std::stoull(m[2])}};
    if (std::regex_search(log, m, std::regex("missed (\\d+) sample\\(s\\) in total")))
      j["recorder"]["missed"] = std::stoull(m[1]);
    std::error_code ec;
    j["recorder"]["file_bytes"] = static_cast<double>(fs::file_size(o.mcap, ec));
    fs::remove(o.mcap, ec);  // Only its size is kept: raw/ should not fill the disk.
  }
  if (o.view) o.view->Stop(SIGINT, 5.0);
  return j;
}

json RunObserversSection(Settings& s, std::vector<Goal>& goals) {
  std::cout << "round trip: nodes alone vs with teleop view (+ a client) and teleop record "
               "--mcap, "
            << s.dds_repetitions << " repetition(s)\n";
  const RunSpec alone_spec{"nodes", true, false, 0, s.cycles, ""};
  RunSpec observed_spec = alone_spec;
  observed_spec.observers = true;
  const RunPairs runs = RunAlternating(s, alone_spec, observed_spec);
  const std::vector<json>& observed = runs.b;
  json ob = ComparePairs(runs, "alone", "observed");
  ob["transport"] = "udp_only";
  std::vector<double> frames, messages, missed;
  for (const json& r : observed) {
    const json o = r.value("observers", json::object());
    frames.push_back(Num(o, "/client/frames"));
    messages.push_back(Num(o, "/recorder/messages"));
    missed.push_back(Num(o, "/recorder/missed"));
    if (o.contains("error")) ob["errors"].push_back(o["error"]);
  }
  ob["client_frames"] = Spread(frames);
  ob["recorder_messages"] = Spread(messages);
  ob["recorder_missed"] = Spread(missed);
  goals.push_back({"round trip with view + client + recorder / without, p50, UDP only",
                   Num(ob, "/ratio/p50/median"), "<=", 1.1, "x"});
  // The same pairs with the nodes at real-time priority (--realtime, docs/realtime.md), the
  // observers at normal priority: what is left when the observers cannot take the nodes' CPU.
  RunSpec alone_rt_spec = alone_spec, observed_rt_spec = observed_spec;
  alone_rt_spec.realtime = observed_rt_spec.realtime = true;
  const std::string refused = WhyRealtimeRefused();
  if (refused.empty()) {
    ob["realtime"] =
        ComparePairs(RunAlternating(s, alone_rt_spec, observed_rt_spec), "alone", "observed");
    goals.push_back({"the same with the nodes at --realtime, p50, UDP only",
                     Num(ob, "/realtime/ratio/p50/median"), "<=", 1.1, "x"});
  } else {
    ob["realtime_skipped"] = refused;  // At SCHED_OTHER the rows would repeat the ones above.
  }
  std::cout << "  observed / alone at p50: "
            << Fmt(ob["ratio"]["p50"].value("median", json(nullptr)), 2)
            << "x, at p99: " << Fmt(ob["ratio"]["p99"].value("median", json(nullptr)), 2)
            << "x; client frames " << Fmt(ob["client_frames"].value("median", json(nullptr)), 0)
            << ", recorder missed " << Fmt(ob["recorder_missed"].value("median", json(nullptr)), 0)
            << "\n  the same with the nodes at --realtime: ";
  if (refused.empty()) {
    std::cout << Fmt(ob["realtime"]["ratio"]["p50"].value("median", json(nullptr)), 2)
              << "x at p50, "
              << Fmt(ob["realtime"]["ratio"]["p99"].value("median", json(nullptr)), 2)
              << "x at p99\n";
  } else {
    std::cout << "skipped (" << refused << ")\n";
  }
  return ob;
}

void WriteObserversMarkdown(std::ostream& md, const json& doc) {
  if (!doc.contains("observers")) return;
  const json& ob = doc["observers"];
  auto med = [](const json& spread, double scale = 1.0) {
    const double v = Num(spread, "/median") * scale;
    return Fmt(json(v), 0);
  };
  md << "## The observers: round trip with and without `teleop view` + client and `teleop "
        "record --mcap`, UDP only (us)\n\n"
     << "master_node + proxy_node alone, and with `teleop view` (a Foxglove client subscribed to "
        "every channel) and `teleop record --mcap` of every topic running, alternating in the "
        "same run (docs/view.md, docs/recording.md).\n\n"
     << "| Nodes | p50 | p90 | p99 | p99.9 | max | lost | client frames | recorder messages | "
        "recorder missed |\n"
     << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const char* who : {"alone", "observed"}) {
    const json& r = ob[who];
    md << "| " << (std::string(who) == "alone" ? "alone" : "with view + recorder");
    for (const char* p : {"p50", "p90", "p99", "p999", "max"})
      md << " | " << med(r["round_trip_us"][p]);
    md << " | " << med(r["lost_samples"]);
    if (std::string(who) == "observed") {
      md << " | " << med(ob["client_frames"]) << " | " << med(ob["recorder_messages"]) << " | "
         << med(ob["recorder_missed"]) << " |\n";
    } else {
      md << " | | | |\n";
    }
  }
  md << "| **ratio with/without** | " << Fmt(ob["ratio"]["p50"].value("median", json(nullptr)), 2)
     << " | | " << Fmt(ob["ratio"]["p99"].value("median", json(nullptr)), 2) << " | | | | | | |\n";
  if (ob.contains("realtime")) {
    const json& rt = ob["realtime"];
    for (const char* who : {"alone", "observed"}) {
      md << "| nodes at --realtime, "
         << (std::string(who) == "alone" ? "alone" : "with view + recorder");
      for (const char* p : {"p50", "p90", "p99", "p999", "max"})
        md << " | " << med(rt[who]["round_trip_us"][p]);
      md << " | " << med(rt[who]["lost_samples"]) << " | | | |\n";
    }
    md << "| **ratio with/without, nodes at --realtime** | "
       << Fmt(rt["ratio"]["p50"].value("median", json(nullptr)), 2) << " | | "
       << Fmt(rt["ratio"]["p99"].value("median", json(nullptr)), 2) << " | | | | | | |\n";
  }
  md << "\n";
}

}  // namespace teleop::tools::benchmarks
