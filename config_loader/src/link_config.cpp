#include <teleop/config/link_config.hpp>
#include <teleop/dds/settings.hpp>

namespace teleop::config {

link::ImpairmentParams LinkImpairmentFor(const LinkDirectionConfig& d) {
  link::ImpairmentParams p;
  p.delay = d.delay_ms * 1e-3;
  p.jitter = d.jitter_ms * 1e-3;
  if (!link::ParseJitterKind(d.jitter, p.jitter_kind))
    p.jitter_kind = static_cast<link::JitterKind>(255);
  p.loss = d.loss;
  if (!link::ParseLossModel(d.loss_model, p.loss_model))
    p.loss_model = static_cast<link::LossModel>(255);
  p.burst_length = d.burst_length;
  p.reorder = d.reorder;
  p.duplicate = d.duplicate;
  p.bandwidth = d.bandwidth;
  p.queue_bytes = d.queue_bytes;
  return p;
}

void AppendLinkProblems(const LinkConfig& link, const dds::DdsConfig& dds,
                        std::vector<std::string>& problems) {
  for (const auto& [name, d] :
       {std::pair<const char*, const LinkDirectionConfig&>{"a_to_b", link.a_to_b},
        std::pair<const char*, const LinkDirectionConfig&>{"b_to_a", link.b_to_a}}) {
    const std::string key = std::string("link.") + name;
    // The model's own rules; the schema's ranges already named a bad single key (ms keys), so
    // only the rule joining two keys is reported here, under the YAML key.
    if (d.loss_model == "gilbert_elliott" && d.burst_length >= 1.0 && d.loss >= 0.0 &&
        d.loss <= 1.0) {
      const double max_loss = d.burst_length / (1.0 + d.burst_length);
      if (d.loss > max_loss) {
        problems.push_back(key + ".loss: expected at most burst_length / (1 + burst_length) = " +
                           core::FormatNumber(max_loss) +
                           " with loss_model gilbert_elliott (a longer burst_length allows more "
                           "loss; independent allows 1), found " +
                           core::FormatNumber(d.loss));
      }
    }
  }
  if (link.enabled && link.relay == "topics" && link.domain == dds.domain) {
    problems.push_back(
        "link.domain: expected a DDS domain other than dds.domain (" + std::to_string(dds.domain) +
        ": the master's side) for the proxy and the slaves, found " + std::to_string(link.domain));
  }
}

}  // namespace teleop::config
