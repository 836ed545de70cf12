#pragma once
// Key `link` of the configuration: the link emulator (link_node, docs/link.md) between domain A
// (dds.domain: the master, and the CLI tools) and domain B (link.domain: the proxy and the
// slaves), each direction with its own impairment. Config units (ms) are converted once, here,
// into the model's SI parameters (link/impairment.hpp).

#include <teleop/link/impairment.hpp>

#include <string>
#include <vector>

namespace teleop::dds {
struct DdsConfig;
}

namespace teleop::config {

/// One direction (keys `link.a_to_b`, `link.b_to_a`).
struct LinkDirectionConfig {
  double delay_ms = 0.0;                   ///< One-way delay d, ms.
  double jitter_ms = 0.0;                  ///< Jitter j, ms: uniform half-width or normal sigma.
  std::string jitter = "uniform";          ///< uniform | normal (truncated at 3 sigma).
  double loss = 0.0;                       ///< Stationary loss rate.
  std::string loss_model = "independent";  ///< independent | gilbert_elliott.
  double burst_length = 1.0;               ///< gilbert_elliott: mean loss burst, samples.
  bool reorder = false;                    ///< false: never released before an earlier sample.
  double duplicate = 0.0;                  ///< Probability of a second copy.
  double bandwidth = 0.0;                  ///< Bytes/s; 0: unlimited.
  double queue_bytes = 65536.0;            ///< Tail-drop limit of the bandwidth queue, bytes.
};

struct LinkConfig {
  /// `teleop launch` starts link_node and puts the master on dds.domain (A), the proxy and the
  /// slaves on link.domain (B).
  bool enabled = false;
  int id = 1;                  ///< LinkState.link_id; `teleop link set --link-id` addresses it.
  int domain = 1;              ///< Domain B; differs from dds.domain when enabled.
  int seed = 1;                ///< Seed of the impairment models (direction B -> A uses seed + 1).
  LinkDirectionConfig a_to_b;  ///< Master -> proxy (and every topic written in domain A).
  LinkDirectionConfig b_to_a;  ///< Proxy -> master (and every topic written in domain B).
  /// topics: the topics between two domains; datagrams: the frames between the master's
  /// emulated host and the others (hosts only), one domain (docs/link.md, "Datagrams").
  std::string relay = "topics";
};

/// The model's parameters of one direction (ms -> s, names -> enums). Validate the result.
link::ImpairmentParams LinkImpairmentFor(const LinkDirectionConfig& direction);

/// The rules of the `link` section no single key states (each "link....: expected ..., found
/// ..."): Gilbert-Elliott loss within its burst length's bound, domain B differing from A.
void AppendLinkProblems(const LinkConfig& link, const dds::DdsConfig& dds,
                        std::vector<std::string>& problems);

}  // namespace teleop::config
