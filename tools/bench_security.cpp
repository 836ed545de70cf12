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
  const std::vector<json>& insecure = runs.a;
  const std::vector<json>& secure = runs.b;
  json sec;
  sec["transport"] = "udp_only";
  sec["secure"] = SummariseRuns(secure);
  sec["insecure"] = SummariseRuns(insecure);
  sec["ratio"]["p50"] = Ratio(secure, insecure, "p50");
  sec["ratio"]["p99"] = Ratio(secure, insecure, "p99");
  doc["security"] = sec;
  doc["raw_runs"]["security"] = {{"secure", secure}, {"insecure", insecure}};
  goals.push_back({"round trip secure / insecure at p50, UDP only", Num(sec, "/ratio/p50/median"),
                   "<=", 1.3, "x"});
  std::cout << "  secure / insecure at p50: "
            << Fmt(sec["ratio"]["p50"].value("median", json(nullptr)), 2)
            << "x, at p99: " << Fmt(sec["ratio"]["p99"].value("median", json(nullptr)), 2) << "x\n";
  // The same pairs with every node at --realtime: the crypto's own cost, without the CPU the
  // secure nodes' extra work takes from each other on 2 cores.
  RunSpec insecure_rt_spec = insecure_spec, secure_rt_spec = secure_spec;
  insecure_rt_spec.realtime = secure_rt_spec.realtime = true;
  const RunPairs rt_runs = RunAlternating(s, insecure_rt_spec, secure_rt_spec);
  const std::vector<json>& insecure_rt = rt_runs.a;
  const std::vector<json>& secure_rt = rt_runs.b;
  json& rt = doc["security"]["realtime"];
  rt["secure"] = SummariseRuns(secure_rt);
  rt["insecure"] = SummariseRuns(insecure_rt);
  rt["ratio"]["p50"] = Ratio(secure_rt, insecure_rt, "p50");
  rt["ratio"]["p99"] = Ratio(secure_rt, insecure_rt, "p99");
  std::cout << "  the same with the nodes at --realtime: "
            << Fmt(rt["ratio"]["p50"].value("median", json(nullptr)), 2) << "x at p50, "
            << Fmt(rt["ratio"]["p99"].value("median", json(nullptr)), 2) << "x at p99\n";
}

}  // namespace teleop::tools::benchmarks
