#include <teleop/link_node/wire.hpp>

#include <cstdio>
#include <sstream>

namespace teleop::link_node {

using teleop_msgs::msg::LinkCommand;
using teleop_msgs::msg::LinkDirectionState;
using teleop_msgs::msg::LinkState;

link::ImpairmentParams ApplyCommand(const LinkCommand& c, link::ImpairmentParams p) {
  const std::uint32_t f = c.fields();
  if (f & LinkField::kDelay) p.delay = c.delay();
  if (f & LinkField::kJitter) p.jitter = c.jitter();
  if (f & LinkField::kJitterKind) p.jitter_kind = static_cast<link::JitterKind>(c.jitter_kind());
  if (f & LinkField::kLoss) p.loss = c.loss();
  if (f & LinkField::kLossModel) p.loss_model = static_cast<link::LossModel>(c.loss_model());
  if (f & LinkField::kBurstLength) p.burst_length = c.burst_length();
  if (f & LinkField::kReorder) p.reorder = c.reorder();
  if (f & LinkField::kDuplicate) p.duplicate = c.duplicate();
  if (f & LinkField::kBandwidth) p.bandwidth = c.bandwidth();
  if (f & LinkField::kQueueBytes) p.queue_bytes = c.queue_bytes();
  return p;
}

void FillCommand(const link::ImpairmentParams& p, LinkCommand& c) {
  c.fields(LinkField::kAll);
  c.delay(p.delay);
  c.jitter(p.jitter);
  c.jitter_kind(static_cast<std::uint8_t>(p.jitter_kind));
  c.loss(p.loss);
  c.loss_model(static_cast<std::uint8_t>(p.loss_model));
  c.burst_length(p.burst_length);
  c.reorder(p.reorder);
  c.duplicate(p.duplicate);
  c.bandwidth(p.bandwidth);
  c.queue_bytes(p.queue_bytes);
}

void FillParams(const link::ImpairmentParams& p, LinkDirectionState& s) {
  s.delay(p.delay);
  s.jitter(p.jitter);
  s.jitter_kind(static_cast<std::uint8_t>(p.jitter_kind));
  s.loss(p.loss);
  s.loss_model(static_cast<std::uint8_t>(p.loss_model));
  s.burst_length(p.burst_length);
  s.reorder(p.reorder);
  s.duplicate(p.duplicate);
  s.bandwidth(p.bandwidth);
  s.queue_bytes(p.queue_bytes);
}

link::ImpairmentParams ParamsOf(const LinkDirectionState& s) {
  link::ImpairmentParams p;
  p.delay = s.delay();
  p.jitter = s.jitter();
  p.jitter_kind = static_cast<link::JitterKind>(s.jitter_kind());
  p.loss = s.loss();
  p.loss_model = static_cast<link::LossModel>(s.loss_model());
  p.burst_length = s.burst_length();
  p.reorder = s.reorder();
  p.duplicate = s.duplicate();
  p.bandwidth = s.bandwidth();
  p.queue_bytes = s.queue_bytes();
  return p;
}

std::string Describe(const link::ImpairmentParams& p) {
  std::ostringstream o;
  o << "delay " << p.delay * 1e3 << " ms, jitter " << p.jitter * 1e3 << " ms "
    << link::ToString(p.jitter_kind) << ", loss " << p.loss << " " << link::ToString(p.loss_model);
  if (p.loss_model == link::LossModel::kGilbertElliott) o << " (burst " << p.burst_length << ")";
  o << ", reorder " << (p.reorder ? "on" : "off") << ", duplicate " << p.duplicate;
  if (p.bandwidth > 0.0) {
    o << ", bandwidth " << p.bandwidth << " bytes/s (queue " << p.queue_bytes << " bytes)";
  } else {
    o << ", bandwidth unlimited";
  }
  return o.str();
}

std::string Describe(const LinkState& s) {
  std::ostringstream o;
  o << "link " << s.link_id() << " (domain " << s.domain_a() << " <-> " << s.domain_b() << ", seed "
    << s.seed() << ") seq " << s.seq() << ", commands applied " << s.commands_applied()
    << " rejected " << s.commands_rejected();
  for (int i = 0; i < 2; ++i) {
    const LinkDirectionState& d = s.direction()[static_cast<std::size_t>(i)];
    char stats[256];
    std::snprintf(stats, sizeof stats,
                  "received %llu forwarded %llu lost %llu queue-dropped %llu overflow %llu "
                  "duplicated %llu; added delay mean %.3f max %.3f ms; release late mean %.1f max "
                  "%.1f us (%llu > 100 us)",
                  static_cast<unsigned long long>(d.received()),
                  static_cast<unsigned long long>(d.forwarded()),
                  static_cast<unsigned long long>(d.dropped_loss()),
                  static_cast<unsigned long long>(d.dropped_queue()),
                  static_cast<unsigned long long>(d.dropped_overflow()),
                  static_cast<unsigned long long>(d.duplicated()), d.delay_mean() * 1e3,
                  d.delay_max() * 1e3, d.lateness_mean() * 1e6, d.lateness_max() * 1e6,
                  static_cast<unsigned long long>(d.late_over_100us()));
    o << "\n  " << (i == 0 ? "A -> B: " : "B -> A: ") << Describe(ParamsOf(d)) << "\n          "
      << stats;
  }
  return o.str();
}

std::string Describe(const LinkCommand& c) {
  std::ostringstream o;
  o << "revision " << c.revision() << " link " << c.link_id() << " directions "
    << ((c.directions() & kAToB) ? "A->B " : "") << ((c.directions() & kBToA) ? "B->A " : "")
    << "fields 0x" << std::hex << c.fields() << std::dec << ": "
    << Describe(ApplyCommand(c, link::ImpairmentParams{}));
  return o.str();
}

}  // namespace teleop::link_node
