#include "wire_harness.hpp"

#include <teleop/config/config.hpp>
#include <teleop/core/master_safety.hpp>
#include <teleop/core/proxy_supervisor.hpp>
#include <teleop/core/slave_supervisor.hpp>
#include <teleop/dds/convert.hpp>
#include <teleop/dds/guarded_type.hpp>
#include <teleop/dds/topics.hpp>
#include <teleop/recording/trajectory.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>

namespace teleop::fuzz {

namespace {

using namespace teleop_msgs::msg;
using eprosima::fastrtps::rtps::SerializedPayload_t;

constexpr std::int64_t kMs = 1'000'000;
// The receiving node's clock at the payload's arrival; the seeds are stamped with it.
constexpr std::int64_t kNow = 1'000'000 * kMs;
constexpr std::uint32_t kSource = 0x5eed0001u;

bool Finite(const core::Vec3& v) { return v.allFinite(); }

Result Malformed() { return {Outcome::kMalformed, ""}; }
Result Rejected() { return {Outcome::kRejected, ""}; }
Result Accepted() { return {Outcome::kAccepted, ""}; }
Result Violation(std::string what) { return {Outcome::kViolation, std::move(what)}; }

std::string Vec(const core::Vec3& v) { return core::FormatVector(v); }

// A wire type through GuardedType: serialise seeds, deserialise payloads, check the counting.
template <typename Msg>
class TypedTarget : public WireTarget {
 public:
  using Setter = std::function<void(Msg&, bool)>;

  std::vector<std::size_t> BoolOffsets() const override {
    std::vector<std::size_t> offsets;
    Msg base = SeedMessages().front();
    for (const Setter& set : bool_fields_) set(base, false);
    const Bytes all_false = Serialise(base);
    for (const Setter& set : bool_fields_) {
      Msg one = base;
      set(one, true);
      const Bytes b = Serialise(one);
      for (std::size_t i = 0; i < std::min(b.size(), all_false.size()); ++i) {
        if (b[i] != all_false[i]) offsets.push_back(i);
      }
    }
    return offsets;
  }

  std::vector<Bytes> Seeds() const override {
    std::vector<Bytes> out;
    for (const Msg& m : SeedMessages()) out.push_back(Serialise(m));
    return out;
  }

  Result Feed(const Bytes& bytes) override {
    SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
    if (!bytes.empty()) std::memcpy(payload.data, bytes.data(), bytes.size());
    payload.length = static_cast<std::uint32_t>(bytes.size());
    Msg msg;
    const std::uint64_t before = dds::MalformedSamples();
    const bool decoded = type_.deserialize(&payload, &msg);
    const std::uint64_t counted = dds::MalformedSamples() - before;
    if (!decoded) {
      return counted == 1 ? Malformed()
                          : Violation("refused by GuardedType but counted " +
                                      std::to_string(counted) + " times");
    }
    if (counted != 0) return Violation("decoded, yet counted as malformed");
    return Check(msg);
  }

 protected:
  virtual std::vector<Msg> SeedMessages() const = 0;
  /// The receiving node's conversion and validation of a decoded sample.
  virtual Result Check(const Msg& msg) = 0;

  Bytes Serialise(const Msg& m) const {
    Msg copy = m;
    auto& type = const_cast<dds::GuardedType<typename dds::MessageTraits<Msg>::PubSubType>&>(type_);
    const std::uint32_t size = type.getSerializedSizeProvider(&copy)();
    SerializedPayload_t payload(size);
    if (!type.serialize(&copy, &payload)) return {};
    return Bytes(payload.data, payload.data + payload.length);
  }

  std::vector<Setter> bool_fields_;

 private:
  dds::GuardedType<typename dds::MessageTraits<Msg>::PubSubType> type_;
};

// ---------------------------------------------------------------------------------------------
// ForceCommand -> master_node: the callback's pre-filter, then StepMasterSafety (adoption at
// once, so a valid command is rendered in the very cycle).
class ForceCommandTarget final : public TypedTarget<ForceCommand> {
 public:
  ForceCommandTarget() {
    params_.adoption_ms = 0.0;
    params_.Validate().ThrowIfAny();
  }
  const char* name() const override { return "ForceCommand"; }

 protected:
  std::vector<ForceCommand> SeedMessages() const override {
    ForceCommand a;
    a.seq(42);
    a.stamp_ns(kNow);
    a.source_id(kSource);
    a.master_seq(41);
    a.master_stamp_ns(kNow - kMs);
    a.force({0.5, -0.25, 1.0});
    ForceCommand b = a;
    b.force({2.0, 0.0, 0.0});
    b.seq(1);
    return {a, b};
  }
  Result Check(const ForceCommand& m) override {
    const core::MasterCommand c = dds::ToMasterCommand(m, kNow);  // master_node's edge.
    const core::MasterCommandVerdict pre =
        core::PrefilterMasterCommand(params_, core::MasterAdmission{}, c, kNow);
    core::MasterSafetyState s;
    const core::MasterSafetyOutput out = core::StepMasterSafety(params_, s, &c, 1, kNow);
    const core::MasterSafetyCounters& k = s.counters;
    if (!Finite(out.force) || out.force.norm() > params_.force_limit * (1 + 1e-12)) {
      return Violation("force to the device " + Vec(out.force));
    }
    const std::uint64_t verdicts =
        k.accepted + k.non_finite + k.stale + k.out_of_order + k.seq_jumps + k.foreign;
    if (verdicts != 1) return Violation("counted " + std::to_string(verdicts) + " verdicts");
    if (pre != core::MasterCommandVerdict::kAccepted && k.accepted != 0) {
      return Violation("the pre-filter drops what the step accepts");
    }
    if (k.accepted == 0) return Rejected();
    // Its age (docs/safety.md "Staleness by age"): a command that echoes a state stamp
    // (master_stamp_ns) is judged by that echo or by the clock estimate its own four timestamps
    // give (core/master_safety.cpp, unit-tested there): it may never echo a state from the
    // future. One without an echo is judged by its own stamp.
    const std::int64_t stale_ns = std::llround(params_.stale_ms * 1e6);
    const bool stale = c.answers_stamp_ns != 0
                           ? c.answers_stamp_ns > kNow
                           : c.stamp_ns < kNow - stale_ns || c.stamp_ns > kNow + stale_ns;
    if (!Finite(c.force) || stale) {
      return Violation("accepted a non-finite or stale command");
    }
    if (out.source_id != c.source_id) return Violation("accepted, not the commanding source");
    return Accepted();
  }

 private:
  core::MasterSafetyParams params_;
};

// ---------------------------------------------------------------------------------------------
// The proxy as it runs: the configuration's engine and field, tracking master kSource.
struct ProxyRig {
  ProxyRig() : config(), field(recording::BuildGuidanceField(config.trajectory)) {
    params.engine = config.engine;
    params.master_timeout = config.proxy.master_timeout_ms * 1e-3;
    params.slave_timeout = config.proxy.slave_timeout_ms * 1e-3;
    params.nominal_dt = 1.0 / config.master.rate_hz;
    params.Validate().ThrowIfAny();
    // Ten samples of master kSource moving along x, the last at kNow - 1 ms; one live slave.
    for (int i = 1; i <= 10; ++i) {
      const std::int64_t t = kNow - (11 - i) * kMs;
      core::ProxyMasterSample m;
      m.position = core::Vec3(0.1 + 1e-4 * i, 0.0, 0.0);
      m.velocity = core::Vec3(0.1, 0.0, 0.0);
      m.seq = static_cast<std::uint64_t>(i);
      m.stamp_ns = t;
      m.source_id = kSource;
      m.arrival_ns = t;
      core::AcceptMasterSample(warm, m);
      core::ProxySlaveSample s;
      s.slave_id = 1;
      s.source_id = kSource + 1;
      s.force_on_proxy = core::Vec3(0.1, 0.0, 0.0);
      s.arrival_ns = t;
      core::AcceptSlaveSample(params, warm, s);
      core::StepProxySupervisor(params, *field, config.fixture, warm, t);
    }
  }
  // The next master sample of kSource (seq 11, at kNow).
  static core::ProxyMasterSample NextMaster() {
    core::ProxyMasterSample m;
    m.position = core::Vec3(0.1011, 0.0, 0.0);
    m.velocity = core::Vec3(0.1, 0.0, 0.0);
    m.seq = 11;
    m.stamp_ns = kNow;
    m.source_id = kSource;
    m.arrival_ns = kNow;
    return m;
  }
  // The step's result and the state are finite; "" or what is not.
  static std::string CheckStep(const core::ProxySupervisorOutput& out,
                               const core::ProxySupervisorState& s) {
    if (!Finite(out.force_on_master)) return "force on the master " + Vec(out.force_on_master);
    if (!Finite(s.engine.proxy_position) || !Finite(s.engine.proxy_velocity)) {
      return "proxy state " + Vec(s.engine.proxy_position) + " " + Vec(s.engine.proxy_velocity);
    }
    if (!Finite(s.slave_force)) return "slave force sum " + Vec(s.slave_force);
    return "";
  }

  config::TeleopConfig config;
  std::shared_ptr<const core::GuidanceField> field;
  core::ProxySupervisorParams params;
  core::ProxySupervisorState warm;
};

// MasterState -> proxy_node: AcceptMasterSample, then one step, from a proxy tracking kSource.
class MasterStateTarget final : public TypedTarget<MasterState> {
 public:
  MasterStateTarget() {
    bool_fields_ = {[](MasterState& m, bool v) { m.force_saturated(v); },
                    [](MasterState& m, bool v) { m.adopting(v); },
                    [](MasterState& m, bool v) { m.resuming(v); }};
  }
  const char* name() const override { return "MasterState"; }

 protected:
  std::vector<MasterState> SeedMessages() const override {
    const core::ProxyMasterSample n = ProxyRig::NextMaster();
    MasterState a;
    a.seq(n.seq);
    a.stamp_ns(n.stamp_ns);
    a.source_id(n.source_id);
    dds::FromVec3(n.position, a.position());
    dds::FromVec3(n.velocity, a.velocity());
    a.applied_force({0.1, 0.2, 0.3});
    a.status(1);
    a.buttons(0);
    a.force_saturated(true);
    a.adopting(false);
    a.resuming(true);
    a.last_command_seq(10);
    a.round_trip_ns(300000);
    a.commands_accepted(10);
    a.command_source_id(7);
    MasterState b = a;  // Clutch held.
    b.buttons(dds::kClutchButton);
    return {a, b};
  }
  Result Check(const MasterState& m) override {
    const core::ProxyMasterSample s = dds::ToProxyMasterSample(m, kNow);  // proxy_node's edge.
    core::ProxySupervisorState st = rig_.warm;
    const bool kept = core::AcceptMasterSample(st, s);
    const core::ProxySupervisorOutput out =
        core::StepProxySupervisor(rig_.params, *rig_.field, rig_.config.fixture, st, kNow);
    if (const std::string p = ProxyRig::CheckStep(out, st); !p.empty()) return Violation(p);
    const std::uint32_t ignored = (st.master_non_finite - rig_.warm.master_non_finite) +
                                  (st.master_foreign - rig_.warm.master_foreign) +
                                  (st.master_duplicates - rig_.warm.master_duplicates);
    if (!kept) {
      return ignored == 1 ? Rejected()
                          : Violation("ignored, counted " + std::to_string(ignored) + " times");
    }
    if (!Finite(s.position) || !Finite(s.velocity)) return Violation("kept a non-finite sample");
    if (!out.command) return Violation("kept, yet not stepped");
    return Accepted();
  }

 private:
  ProxyRig rig_;
};

// SlaveState -> proxy_node: AcceptSlaveSample, then a step on the next master sample.
class SlaveStateTarget final : public TypedTarget<SlaveState> {
 public:
  const char* name() const override { return "SlaveState"; }

 protected:
  std::vector<SlaveState> SeedMessages() const override {
    SlaveState a;
    a.seq(100);
    a.stamp_ns(kNow);
    a.source_id(kSource + 1);
    a.slave_id(1);
    a.proxy_seq(10);
    a.position({0.1, 0.0, 0.0});
    a.force_on_proxy({0.2, -0.1, 0.05});
    a.scale({1.0, 1.0, 1.0});
    a.status(1);
    SlaveState b = a;  // A second slave id.
    b.slave_id(2);
    b.source_id(kSource + 2);
    return {a, b};
  }
  Result Check(const SlaveState& m) override {
    core::ProxySlaveSample s;  // proxy_node's edge (OnSlaveState).
    s.slave_id = m.slave_id();
    s.source_id = m.source_id();
    s.force_on_proxy = dds::ToVec3(m.force_on_proxy());
    s.arrival_ns = kNow;
    core::ProxySupervisorState st = rig_.warm;
    const bool accepted = core::AcceptSlaveSample(rig_.params, st, s);
    core::AcceptMasterSample(st, ProxyRig::NextMaster());
    const core::ProxySupervisorOutput out =
        core::StepProxySupervisor(rig_.params, *rig_.field, rig_.config.fixture, st, kNow);
    if (const std::string p = ProxyRig::CheckStep(out, st); !p.empty()) return Violation(p);
    if (!accepted) {
      return st.slaves_rejected == rig_.warm.slaves_rejected + 1
                 ? Rejected()
                 : Violation("rejected, not counted in slaves_rejected");
    }
    if (!Finite(s.force_on_proxy)) return Violation("accepted a non-finite force");
    return Accepted();
  }

 private:
  ProxyRig rig_;
};

// ---------------------------------------------------------------------------------------------
// The slave as it runs (default slave of the configuration), locked to proxy kSource.
struct SlaveRig {
  SlaveRig() {
    const config::TeleopConfig config;
    params.channel = config::SlaveChannelParamsFor(config.slaves.front(), config.slave);
    params.slave_id = 1;
    params.proxy_timeout = config.slave.proxy_timeout_ms * 1e-3;
    params.Validate().ThrowIfAny();
    filter = core::DesignTremorFilter(params.channel.tremor);
    core::ResetSlaveSupervisor(params, warm);
    for (int i = 1; i <= 10; ++i) {
      core::ProxySample p = Proxy(static_cast<std::uint64_t>(i), kNow - (11 - i) * kMs);
      Step(warm, &p, 1, kNow - (11 - i) * kMs);
    }
  }
  static core::ProxySample Proxy(std::uint64_t seq, std::int64_t t) {
    core::ProxySample p;
    p.position = core::Vec3(1e-5 * static_cast<double>(seq), 0.0, 0.0);
    p.seq = seq;
    p.stamp_ns = t;
    p.source_id = kSource;
    p.tracking = true;
    p.arrival_ns = t;
    return p;
  }
  core::SlaveSupervisorOutput Step(core::SlaveSupervisorState& s, const core::ProxySample* p, int n,
                                   std::int64_t t) const {
    core::SlaveSupervisorInput in;
    in.samples = p;
    in.sample_count = n;
    in.now_ns = t;
    in.dt = 1e-3;
    return core::StepSlaveSupervisor(params, filter, s, in);
  }
  // "" or what is not finite or beyond the slave's force limit.
  std::string CheckStep(const core::SlaveSupervisorOutput& out) const {
    const core::SlaveChannelOutput& c = out.channel;
    if (!Finite(c.target) || !Finite(c.coupling_force) || !Finite(c.force_on_proxy)) {
      return "slave output " + Vec(c.target) + " " + Vec(c.coupling_force) + " " +
             Vec(c.force_on_proxy);
    }
    if (c.coupling_force.norm() > params.channel.limits.max_force * (1 + 1e-9)) {
      return "coupling force " + Vec(c.coupling_force) + " above the limit";
    }
    return "";
  }

  core::SlaveSupervisorParams params;
  core::TremorFilterDesign filter;
  core::SlaveSupervisorState warm;
};

// ProxyState -> slave_node: one step of the supervisor with the sample.
class ProxyStateTarget final : public TypedTarget<ProxyState> {
 public:
  ProxyStateTarget() {
    bool_fields_ = {[](ProxyState& m, bool v) { m.speed_guidance(v); },
                    [](ProxyState& m, bool v) { m.second_master(v); }};
  }
  const char* name() const override { return "ProxyState"; }

 protected:
  std::vector<ProxyState> SeedMessages() const override {
    const core::ProxySample p = SlaveRig::Proxy(11, kNow);
    ProxyState a;
    a.seq(p.seq);
    a.stamp_ns(p.stamp_ns);
    a.source_id(p.source_id);
    a.master_seq(500);
    dds::FromVec3(p.position, a.position());
    a.s(0.25);
    a.delta_d({0.0, 1.0, 0.0});
    a.v_d(0.2);
    a.k_s(5.0);
    a.force_on_master({0.1, 0.0, 0.0});
    a.fixture(3);
    a.speed_guidance(true);
    a.status(1);
    a.master_buttons(0);
    a.slaves_active(1);
    a.master_source(kSource + 9);
    a.second_master(false);
    ProxyState b = a;  // Clutch held.
    b.master_buttons(dds::kClutchButton);
    return {a, b};
  }
  Result Check(const ProxyState& m) override {
    core::ProxySample p = dds::ToProxySample(m, kNow);  // slave_node's edge.
    core::SlaveSupervisorState st = rig_.warm;
    const core::SlaveSupervisorOutput out = rig_.Step(st, &p, 1, kNow);
    if (const std::string problem = rig_.CheckStep(out); !problem.empty())
      return Violation(problem);
    const core::SlaveSupervisorCounters& k = st.counters;
    const core::SlaveSupervisorCounters& w = rig_.warm.counters;
    const std::uint64_t ignored = (k.non_finite - w.non_finite) + (k.foreign - w.foreign) +
                                  (k.out_of_order - w.out_of_order) + (k.seq_jumps - w.seq_jumps);
    if (ignored > 1) return Violation("one sample counted " + std::to_string(ignored) + " times");
    if (ignored == 1) return Rejected();
    if (st.proxy_seq != p.seq) return Violation("neither counted nor taken");
    if (!Finite(p.position)) return Violation("took a non-finite position");
    return Accepted();
  }

 private:
  SlaveRig rig_;
};

// SlaveCommand -> slave_node: TakeScaleCommand, then a step with the new scale.
class SlaveCommandTarget final : public TypedTarget<SlaveCommand> {
 public:
  const char* name() const override { return "SlaveCommand"; }

 protected:
  std::vector<SlaveCommand> SeedMessages() const override {
    SlaveCommand a;
    a.revision(5);
    a.stamp_ns(kNow);
    a.slave_id(1);
    a.scale({0.5, 0.5, 2.0});
    SlaveCommand b = a;
    b.slave_id(0);
    b.scale({1.0, 1.0, 1.0});
    return {a, b};
  }
  Result Check(const SlaveCommand& m) override {
    const core::ScaleCommand c = dds::ToScaleCommand(m);  // slave_node's edge.
    core::SlaveSupervisorState st = rig_.warm;
    const core::ScaleCommandVerdict v = core::TakeScaleCommand(rig_.params, st, c);
    core::ProxySample p = SlaveRig::Proxy(11, kNow);
    const core::SlaveSupervisorOutput out = rig_.Step(st, &p, 1, kNow);
    if (const std::string problem = rig_.CheckStep(out); !problem.empty())
      return Violation(problem);
    switch (v) {
      case core::ScaleCommandVerdict::kAccepted:
        if (!core::IsValidMotionScale(c.scale) || !(st.scale == c.scale)) {
          return Violation("accepted scale " + Vec(c.scale));
        }
        return Accepted();
      case core::ScaleCommandVerdict::kBadScale:
        return st.counters.commands_rejected == rig_.warm.counters.commands_rejected + 1
                   ? Rejected()
                   : Violation("bad scale not counted");
      case core::ScaleCommandVerdict::kNotForThisSlave:
      case core::ScaleCommandVerdict::kOld:
        return st.scale == rig_.warm.scale ? Rejected() : Violation("ignored, yet taken");
    }
    return Violation("unknown verdict");
  }

 private:
  SlaveRig rig_;
};

// ---------------------------------------------------------------------------------------------
// FixtureCommand -> proxy_node: dds::FromMessage.
class FixtureCommandTarget final : public TypedTarget<FixtureCommand> {
 public:
  FixtureCommandTarget() {
    bool_fields_ = {[](FixtureCommand& m, bool v) { m.speed_guidance(v); }};
  }
  const char* name() const override { return "FixtureCommand"; }

 protected:
  std::vector<FixtureCommand> SeedMessages() const override {
    FixtureCommand a;
    a.revision(3);
    a.stamp_ns(kNow);
    a.fixture(3);
    a.speed_guidance(true);
    FixtureCommand b = a;
    b.fixture(0);
    b.speed_guidance(false);
    return {a, b};
  }
  Result Check(const FixtureCommand& m) override {
    core::FixtureSelection s;
    s.kind = core::FixtureKind::kActive;
    const std::string problem = dds::FromMessage(m, s);
    unsigned char raw_bool = 0;
    static_assert(sizeof(bool) == 1, "one byte per boolean");
    std::memcpy(&raw_bool, &const_cast<FixtureCommand&>(m).speed_guidance(), 1);
    if (raw_bool > 1) return Violation("decoded a boolean byte " + std::to_string(raw_bool));
    if (!problem.empty()) {
      return s.kind == core::FixtureKind::kActive ? Rejected() : Violation("rejected, yet changed");
    }
    if (m.fixture() > 3) return Violation("accepted fixture code " + std::to_string(m.fixture()));
    return Accepted();
  }
};

// Trajectory -> proxy_node's worker: dds::FromMessage, then core::BuildGuidanceField.
class TrajectoryTarget final : public TypedTarget<Trajectory> {
 public:
  TrajectoryTarget() {
    bool_fields_ = {[](Trajectory& m, bool v) { m.closed(v); }};
  }
  const char* name() const override { return "Trajectory"; }

 protected:
  std::vector<Trajectory> SeedMessages() const override {
    core::TrajectorySpec t = base_;
    t.curve.kind = core::CurveKind::kPolyline;
    t.curve.points.clear();
    for (int i = 0; i < 12; ++i) {
      const double a = 2.0 * M_PI * i / 12.0;
      t.curve.points.emplace_back(0.1 * std::cos(a), 0.1 * std::sin(a), 0.0);
    }
    t.curve.closed = true;
    t.speed.kind = core::SpeedKind::kSampled;
    t.speed.s = {0.0, 0.5, 1.0};
    t.speed.values = {0.1, 0.3, 0.1};
    Trajectory polyline = dds::ToMessage(t, 7);
    polyline.stamp_ns(kNow);
    Trajectory circle = dds::ToMessage(base_, 8);  // The configuration's circle, cosine speed.
    circle.stamp_ns(kNow);
    core::TrajectorySpec h = base_;
    h.curve.kind = core::CurveKind::kHelix;
    h.curve.radius = 0.05;
    h.curve.pitch = 0.01;
    h.curve.turns = 2.0;
    h.speed.kind = core::SpeedKind::kConstant;
    h.speed.speed = 0.1;
    Trajectory helix = dds::ToMessage(h, 9);
    return {polyline, circle, helix};
  }
  Result Check(const Trajectory& m) override {
    core::TrajectorySpec t = base_;
    if (!dds::FromMessage(m, t).empty()) return Rejected();
    std::shared_ptr<const core::GuidanceField> field;
    try {
      field = std::make_shared<const core::GuidanceField>(core::BuildGuidanceField(t));
    } catch (const std::exception&) {
      return Rejected();
    }
    if (!field) return Violation("no field and no error");
    for (const core::Vec3& x :
         {core::Vec3(0.1, 0.0, 0.0), core::Vec3(0.0, 0.0, 0.0), core::Vec3(-0.3, 0.2, 0.1)}) {
      const core::GuidanceSample g = field->Evaluate(x);
      if (!std::isfinite(g.s) || g.s < 0.0 || g.s > 1.0 || !Finite(g.closest) ||
          !Finite(g.direction) || !std::isfinite(g.speed) || !std::isfinite(g.distance)) {
        return Violation("field of an accepted trajectory at " + Vec(x) + ": s " +
                         core::FormatNumber(g.s) + " closest " + Vec(g.closest) + " speed " +
                         core::FormatNumber(g.speed));
      }
    }
    return Accepted();
  }

 private:
  core::TrajectorySpec base_ = config::TeleopConfig().trajectory;
};

}  // namespace

std::vector<std::unique_ptr<WireTarget>> MakeTargets() {
  std::vector<std::unique_ptr<WireTarget>> t;
  t.push_back(std::make_unique<ForceCommandTarget>());
  t.push_back(std::make_unique<MasterStateTarget>());
  t.push_back(std::make_unique<ProxyStateTarget>());
  t.push_back(std::make_unique<SlaveStateTarget>());
  t.push_back(std::make_unique<SlaveCommandTarget>());
  t.push_back(std::make_unique<FixtureCommandTarget>());
  t.push_back(std::make_unique<TrajectoryTarget>());
  return t;
}

std::vector<Bytes> KnownBadPayloads(const WireTarget& target) {
  std::vector<Bytes> out;
  const Bytes seed = target.Seeds().front();
  Bytes wrong_header = seed;  // 00 07 00 00: no such encapsulation (BadParamException).
  wrong_header[0] = 0x00;
  wrong_header[1] = 0x07;
  wrong_header[2] = wrong_header[3] = 0x00;
  out.push_back(wrong_header);
  out.push_back(Bytes(seed.size(), 0xFF));  // Header and body 0xFF.
  Bytes ff_body(seed.size(), 0xFF);         // Valid header, body 0xFF (booleans 0xFF).
  std::copy(seed.begin(), seed.begin() + 4, ff_body.begin());
  out.push_back(ff_body);
  for (std::size_t offset : target.BoolOffsets()) {
    for (unsigned char value : {0x02, 0xFF}) {  // A boolean that is neither 0 nor 1.
      Bytes b = seed;
      b[offset] = value;
      out.push_back(b);
    }
  }
  out.push_back(Bytes(seed.begin(), seed.begin() + 4));  // Header only.
  out.push_back(Bytes{});                                // Nothing.
  return out;
}

// --------------------------------------------------------------------------------------------
Mutator::Mutator(std::uint64_t seed) : state_(seed * 0x9E3779B97F4A7C15ull + 1) {}

std::uint64_t Mutator::Next() {  // splitmix64
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

void Mutator::MutateOnce(Bytes& b) {
  switch (Below(11)) {
    case 0: {  // Bit flips.
      const std::size_t n = 1 + Below(8);
      for (std::size_t i = 0; i < n && !b.empty(); ++i) b[Below(b.size())] ^= 1u << Below(8);
      break;
    }
    case 1: {  // A run of one byte value.
      if (b.empty()) break;
      const std::size_t at = Below(b.size());
      const std::size_t len = 1 + Below(std::min<std::size_t>(32, b.size() - at));
      std::fill(b.begin() + static_cast<long>(at), b.begin() + static_cast<long>(at + len),
                static_cast<unsigned char>(Next()));
      break;
    }
    case 2:  // Truncation.
      b.resize(Below(b.size() + 1));
      break;
    case 3: {  // Extension by random bytes.
      const std::size_t n = 1 + Below(64);
      for (std::size_t i = 0; i < n; ++i) b.push_back(static_cast<unsigned char>(Next()));
      break;
    }
    case 4: {  // Encapsulation header variants (CDR, PL_CDR, CDR2, D_CDR, XML, garbage; options).
      static const unsigned char kIds[][2] = {{0, 0}, {0, 1}, {0, 2},       {0, 3},      {0, 6},
                                              {0, 7}, {0, 8}, {0, 9},       {0, 10},     {0, 11},
                                              {0, 4}, {1, 0}, {0xFF, 0xFF}, {0x80, 0x01}};
      if (b.size() < 4) b.resize(4, 0);
      const auto& id = kIds[Below(sizeof(kIds) / sizeof(kIds[0]))];
      b[0] = id[0];
      b[1] = id[1];
      const std::uint64_t options = Next();
      b[2] = (options & 1) ? static_cast<unsigned char>(options >> 8) : 0;
      b[3] = (options & 2) ? static_cast<unsigned char>(options >> 16) : 0;
      break;
    }
    case 5:  // 0xFF or 0x00 fill from an offset.
    case 6: {
      if (b.empty()) break;
      const std::size_t at = Below(b.size());
      std::fill(b.begin() + static_cast<long>(at), b.end(), (Next() & 1) ? 0xFF : 0x00);
      break;
    }
    case 7: {  // Random bytes of a random length (header kept half the time).
      const Bytes old = b;
      b.resize(Below(2 * old.size() + 16));
      for (auto& x : b) x = static_cast<unsigned char>(Next());
      if ((Next() & 1) && b.size() >= 4 && old.size() >= 4) std::copy_n(old.begin(), 4, b.begin());
      break;
    }
    case 8: {  // A special double at an 8-aligned body offset.
      static const double kValues[] = {std::numeric_limits<double>::quiet_NaN(),
                                       std::numeric_limits<double>::infinity(),
                                       -std::numeric_limits<double>::infinity(),
                                       1e300,
                                       -1e300,
                                       1e-310,
                                       -0.0,
                                       1e18,
                                       std::numeric_limits<double>::max()};
      if (b.size() < 12) break;
      const std::size_t at = 4 + 8 * Below((b.size() - 4) / 8);
      const double v = kValues[Below(sizeof(kValues) / sizeof(kValues[0]))];
      std::memcpy(&b[at], &v, sizeof v);
      break;
    }
    case 9: {  // A special 32-bit integer at a 4-aligned body offset (lengths, counts, ids, codes).
      static const std::uint32_t kValues[] = {0u,          1u,          2u,          3u,
                                              4u,          255u,        0x7FFFFFFFu, 0x80000000u,
                                              0xFFFFFFFFu, 0xFFFFFFF0u, 1000001u,    3000000u};
      if (b.size() < 8) break;
      const std::size_t at = 4 + 4 * Below((b.size() - 4) / 4);
      const std::uint32_t v = kValues[Below(sizeof(kValues) / sizeof(kValues[0]))];
      std::memcpy(&b[at], &v, sizeof v);
      break;
    }
    default: {  // A special 64-bit integer (seq, stamps, revisions) at an 8-aligned body offset.
      static const std::uint64_t kValues[] = {
          0ull, 1ull, ~0ull, ~0ull - 1, 1ull << 63, (1ull << 63) - 1, 1001ull};
      if (b.size() < 12) break;
      const std::size_t at = 4 + 8 * Below((b.size() - 4) / 8);
      const std::uint64_t v = kValues[Below(sizeof(kValues) / sizeof(kValues[0]))];
      std::memcpy(&b[at], &v, sizeof v);
      break;
    }
  }
}

Bytes Mutator::Mutate(const Bytes& seed_payload) {
  Bytes b = seed_payload;
  const std::size_t n = 1 + Below(3);
  for (std::size_t i = 0; i < n; ++i) MutateOnce(b);
  return b;
}

std::string Hex(const Bytes& b, std::size_t max_bytes) {
  static const char* kDigits = "0123456789abcdef";
  std::string s;
  for (std::size_t i = 0; i < b.size() && i < max_bytes; ++i) {
    if (i) s += ' ';
    s += kDigits[b[i] >> 4];
    s += kDigits[b[i] & 15];
  }
  if (b.size() > max_bytes) s += " ... (" + std::to_string(b.size()) + " bytes)";
  return s;
}

}  // namespace teleop::fuzz
