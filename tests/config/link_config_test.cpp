// The `link` section (config_loader/include/teleop/config/link_config.hpp, docs/link.md): its
// conversion into the model's SI parameters and one test per error, each naming the key, the
// expected and the found value.
#include "config_errors.hpp"

#include <teleop/config/config.hpp>

#include <gtest/gtest.h>

#include <string>

namespace teleop::config {
namespace {

TEST(LinkConfig, DefaultsAreOffAndTheModelsDefaults) {
  const TeleopConfig c = LoadConfigText("{}");
  EXPECT_FALSE(c.link.enabled);
  for (const LinkDirectionConfig* d : {&c.link.a_to_b, &c.link.b_to_a}) {
    const link::ImpairmentParams p = LinkImpairmentFor(*d);
    EXPECT_TRUE(p.Validate().empty());
    const link::ImpairmentParams model;
    EXPECT_EQ(p.delay, model.delay);
    EXPECT_EQ(p.jitter, model.jitter);
    EXPECT_EQ(p.loss, model.loss);
    EXPECT_EQ(p.queue_bytes, model.queue_bytes);
    EXPECT_EQ(p.reorder, model.reorder);
  }
}

TEST(LinkConfig, ASectionLoadsAndConvertsMillisecondsToSeconds) {
  const TeleopConfig c = LoadConfigText(
      "dds: {domain: 3}\n"
      "link:\n"
      "  enabled: true\n"
      "  id: 2\n"
      "  domain: 4\n"
      "  seed: 99\n"
      "  a_to_b: {delay_ms: 20, jitter_ms: 1.5, jitter: normal, reorder: true}\n"
      "  b_to_a: {loss: 0.2, loss_model: gilbert_elliott, burst_length: 5, duplicate: 0.01, "
      "bandwidth: 125000, queue_bytes: 4000}\n");
  EXPECT_TRUE(c.link.enabled);
  EXPECT_EQ(c.link.id, 2);
  EXPECT_EQ(c.link.domain, 4);
  EXPECT_EQ(c.link.seed, 99);
  const link::ImpairmentParams ab = LinkImpairmentFor(c.link.a_to_b);
  EXPECT_DOUBLE_EQ(ab.delay, 0.020);
  EXPECT_DOUBLE_EQ(ab.jitter, 0.0015);
  EXPECT_EQ(ab.jitter_kind, link::JitterKind::kNormal);
  EXPECT_TRUE(ab.reorder);
  const link::ImpairmentParams ba = LinkImpairmentFor(c.link.b_to_a);
  EXPECT_EQ(ba.loss_model, link::LossModel::kGilbertElliott);
  EXPECT_DOUBLE_EQ(ba.loss, 0.2);
  EXPECT_DOUBLE_EQ(ba.burst_length, 5.0);
  EXPECT_DOUBLE_EQ(ba.duplicate, 0.01);
  EXPECT_DOUBLE_EQ(ba.bandwidth, 125000.0);
  EXPECT_DOUBLE_EQ(ba.queue_bytes, 4000.0);
  EXPECT_TRUE(ba.Validate().empty());
}

TEST(LinkConfig, EveryBadValueIsNamed) {
  ExpectError("link: {a_to_b: {delay_ms: -1}}",
              "link.a_to_b.delay_ms: expected a value in [0, 60000] ms, found -1");
  ExpectError("link: {b_to_a: {jitter_ms: 70000}}", "link.b_to_a.jitter_ms: expected");
  ExpectError("link: {a_to_b: {jitter: gauss}}",
              "link.a_to_b.jitter: expected one of uniform, normal, found 'gauss'");
  ExpectError("link: {a_to_b: {loss: 1.5}}",
              "link.a_to_b.loss: expected a value in [0, 1], found 1.5");
  ExpectError("link: {a_to_b: {loss_model: bursty}}", "link.a_to_b.loss_model: expected one of");
  ExpectError("link: {a_to_b: {burst_length: 0.5}}", "link.a_to_b.burst_length: expected");
  ExpectError("link: {b_to_a: {duplicate: -0.1}}", "link.b_to_a.duplicate: expected");
  ExpectError("link: {b_to_a: {bandwidth: -5}}", "link.b_to_a.bandwidth: expected");
  ExpectError("link: {b_to_a: {queue_bytes: 0}}", "link.b_to_a.queue_bytes: expected");
  ExpectError("link: {domain: 300}", "link.domain: expected an integer in [0, 232]");
  ExpectError("link: {seed: -1}", "link.seed: expected");
  ExpectError("link: {a_to_b: {delay: 20}}", "delay");  // Unknown key (the unit is in the name).
}

TEST(LinkConfig, GilbertElliottLossIsBoundedByItsBurstLength) {
  ExpectError("link: {b_to_a: {loss: 0.6, loss_model: gilbert_elliott, burst_length: 1}}",
              "link.b_to_a.loss: expected at most burst_length / (1 + burst_length) = 0.5");
  EXPECT_EQ(ErrorOf("link: {b_to_a: {loss: 0.6, loss_model: gilbert_elliott, burst_length: 2}}"),
            "");
  EXPECT_EQ(ErrorOf("link: {b_to_a: {loss: 1}}"), "");  // Independent: the link is down.
}

TEST(LinkConfig, AnEnabledLinkNeedsASecondDomain) {
  ExpectError("dds: {domain: 5}\nlink: {enabled: true, domain: 5}",
              "link.domain: expected a DDS domain other than dds.domain (5");
  EXPECT_EQ(ErrorOf("dds: {domain: 5}\nlink: {enabled: false, domain: 5}"), "");
  EXPECT_EQ(ErrorOf("dds: {domain: 5}\nlink: {enabled: true, domain: 6}"), "");
}

}  // namespace
}  // namespace teleop::config
