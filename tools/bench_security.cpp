// `teleop bench --sections security` (docs/benchmarks.md, docs/security.md "Cost"): the round
// trip of master_node + proxy_node on UDP, secure (a keystore made for the run) and insecure,
// alternating in the same run; then the same pairs with every node at --realtime, so that the
// secure nodes' extra CPU cannot delay each other's loops and what is left is the cost of each
// message.
#include "bench.hpp"

#include <teleop/dds/security.hpp>

#include <iostream>

namespace teleop::tools::benchmarks {

void RunSecuritySection(Settings& s, json& doc, std::vector<Goal>& goals) {
  std::cout << "round trip: secure vs insecure nodes, " << s.dds_repetitions << " repetition(s)\n";
  const fs::path keystore = s.raw / "keys";
  dds::KeystoreOptions keys;
  keys.domain = s.domain;
  keys.force = true;
  keys.valid_days = 1.0;
  dds::CreateKeystore(keystore.string(), keys);
  const RunSpec insecure_spec{"nodes", true, false, 0, s.cycles, ""};
  RunSpec secure_spec = insecure_spec;
  secure_spec.keystore = keystore.string();
  const RunPairs runs = RunAlternating(s, insecure_spec, secure_spec);
  json sec = ComparePairs(runs, "insecure", "secure");
  sec["transport"] = "udp_only";
  doc["security"] = sec;
  doc["raw_runs"]["security"] = {{"secure", runs.b}, {"insecure", runs.a}};
  goals.push_back({"round trip secure / insecure at p50, UDP only", Num(sec, "/ratio/p50/median"),
                   "<=", 1.3, "x"});
  std::cout << "  secure / insecure at p50: "
            << Fmt(sec["ratio"]["p50"].value("median", json(nullptr)), 2)
            << "x, at p99: " << Fmt(sec["ratio"]["p99"].value("median", json(nullptr)), 2) << "x\n";
  // The same pairs with every node at --realtime: the crypto's own cost, without the CPU the
  // secure nodes' extra work takes from each other on 2 cores.
  RunSpec insecure_rt_spec = insecure_spec, secure_rt_spec = secure_spec;
  insecure_rt_spec.realtime = secure_rt_spec.realtime = true;
  if (const std::string why = WhyRealtimeRefused(); !why.empty()) {
    // Refused, the nodes would run at SCHED_OTHER and the rows would repeat the ones above.
    doc["security"]["realtime_skipped"] = why;
    std::cout << "  the same with the nodes at --realtime: skipped (" << why << ")\n";
    return;
  }
  const json& rt = doc["security"]["realtime"] =
      ComparePairs(RunAlternating(s, insecure_rt_spec, secure_rt_spec), "insecure", "secure");
  std::cout << "  the same with the nodes at --realtime: "
            << Fmt(rt["ratio"]["p50"].value("median", json(nullptr)), 2) << "x at p50, "
            << Fmt(rt["ratio"]["p99"].value("median", json(nullptr)), 2) << "x at p99\n";
}

}  // namespace teleop::tools::benchmarks
