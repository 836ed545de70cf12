#include <teleop/link/impairment.hpp>

#include <algorithm>
#include <cmath>

namespace teleop::link {
namespace {

constexpr double kMaxSeconds = 60.0;  // The configuration's longest delay (schema::kMaxDelayS).
constexpr double kTwoPi = 6.283185307179586476925286766559;

std::uint64_t SplitMix64(std::uint64_t& x) noexcept {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t Rotl(std::uint64_t x, int k) noexcept { return (x << k) | (x >> (64 - k)); }

// xoshiro256** (Blackman and Vigna): fast, 256-bit state, defined bit for bit on every platform.
std::uint64_t Next(ImpairmentState& s) noexcept {
  auto& r = s.rng;
  const std::uint64_t result = Rotl(r[1] * 5, 7) * 9;
  const std::uint64_t t = r[1] << 17;
  r[2] ^= r[0];
  r[3] ^= r[1];
  r[1] ^= r[2];
  r[0] ^= r[3];
  r[2] ^= t;
  r[3] = Rotl(r[3], 45);
  return result;
}

bool Finite(double v) { return std::isfinite(v); }

double Jitter(const ImpairmentParams& p, ImpairmentState& s) noexcept {
  if (p.jitter <= 0.0) return 0.0;
  if (p.jitter_kind == JitterKind::kUniform) return p.jitter * (2.0 * NextUniform(s) - 1.0);
  // Truncated normal: redraw outside the bound (P = 0.27 % per draw); clamp after 16 draws.
  double z = 0.0;
  for (int i = 0; i < 16; ++i) {
    z = NextNormal(s);
    if (std::abs(z) <= kNormalJitterBound) break;
  }
  return p.jitter * std::clamp(z, -kNormalJitterBound, kNormalJitterBound);
}

std::int64_t ToNs(double seconds) noexcept {
  return static_cast<std::int64_t>(std::llround(seconds * 1e9));
}

}  // namespace

core::ProblemList ImpairmentParams::Validate() const {
  core::ProblemList p;
  const auto seconds = [&](double v, const char* key) {
    p.Require(Finite(v) && v >= 0.0 && v <= kMaxSeconds, key, "a value in [0, 60] s", v);
  };
  seconds(delay, "delay");
  seconds(jitter, "jitter");
  p.Require(jitter_kind == JitterKind::kUniform || jitter_kind == JitterKind::kNormal,
            "jitter_kind", "uniform or normal", static_cast<double>(jitter_kind));
  p.Require(loss_model == LossModel::kIndependent || loss_model == LossModel::kGilbertElliott,
            "loss_model", "independent or gilbert_elliott", static_cast<double>(loss_model));
  p.Require(Finite(loss) && loss >= 0.0 && loss <= 1.0, "loss", "a probability in [0, 1]", loss);
  const bool burst_ok = Finite(burst_length) && burst_length >= 1.0 && burst_length <= 1e6;
  p.Require(burst_ok, "burst_length", "a mean burst in [1, 1e+06] samples", burst_length);
  if (loss_model == LossModel::kGilbertElliott && burst_ok && Finite(loss) && loss >= 0.0) {
    // p = L r / (1 - L) must be a probability: L <= b / (1 + b).
    const double max_loss = burst_length / (1.0 + burst_length);
    p.Require(loss <= max_loss, "loss",
              "at most b / (1 + b) = " + core::FormatNumber(max_loss) +
                  " with loss_model gilbert_elliott and burst_length b = " +
                  core::FormatNumber(burst_length) + " (a longer burst allows more loss)",
              loss);
  }
  p.Require(Finite(duplicate) && duplicate >= 0.0 && duplicate <= 1.0, "duplicate",
            "a probability in [0, 1]", duplicate);
  p.Require(Finite(bandwidth) && bandwidth >= 0.0 && bandwidth <= 1e12, "bandwidth",
            "a rate in [0, 1e+12] bytes/s (0: unlimited)", bandwidth);
  p.Require(Finite(queue_bytes) && queue_bytes > 0.0 && queue_bytes <= 1e12, "queue_bytes",
            "a size in (0, 1e+12] bytes", queue_bytes);
  return p;
}

ImpairmentState MakeImpairmentState(std::uint64_t seed) noexcept {
  ImpairmentState s;
  std::uint64_t x = seed;
  for (auto& word : s.rng) word = SplitMix64(x);  // SplitMix64 never gives four zeros.
  return s;
}

double NextUniform(ImpairmentState& state) noexcept {
  return static_cast<double>(Next(state) >> 11) * 0x1.0p-53;
}

double NextNormal(ImpairmentState& state) noexcept {
  const double u1 = 1.0 - NextUniform(state);  // (0, 1]: the logarithm is finite.
  const double u2 = NextUniform(state);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(kTwoPi * u2);
}

GilbertElliott GilbertElliottOf(const ImpairmentParams& params) noexcept {
  GilbertElliott ge;
  ge.r = 1.0 / params.burst_length;
  ge.p = params.loss >= 1.0 ? 1.0 : std::min(1.0, params.loss * ge.r / (1.0 - params.loss));
  return ge;
}

Decision Impair(const ImpairmentParams& params, ImpairmentState& state, std::int64_t arrival_ns,
                std::size_t bytes) noexcept {
  Decision d;
  // Queue and serialisation at the bottleneck.
  std::int64_t sent_ns = arrival_ns;
  if (params.bandwidth > 0.0) {
    const std::int64_t backlog_ns = std::max<std::int64_t>(0, state.busy_until_ns - arrival_ns);
    const double backlog_bytes = static_cast<double>(backlog_ns) * 1e-9 * params.bandwidth;
    if (backlog_bytes + static_cast<double>(bytes) > params.queue_bytes) {
      d.drop = Drop::kQueueFull;
      return d;
    }
    const std::int64_t start_ns = std::max(arrival_ns, state.busy_until_ns);
    state.busy_until_ns = start_ns + ToNs(static_cast<double>(bytes) / params.bandwidth);
    sent_ns = state.busy_until_ns;
  }
  // Loss on the wire.
  bool lost = false;
  if (params.loss_model == LossModel::kIndependent) {
    lost = params.loss > 0.0 && NextUniform(state) < params.loss;
  } else {
    const GilbertElliott ge = GilbertElliottOf(params);
    const double u = NextUniform(state);
    state.bad = state.bad ? !(u < ge.r) : (u < ge.p);
    lost = state.bad;
  }
  if (lost) {
    d.drop = Drop::kLoss;
    return d;
  }
  // Propagation with jitter, order, copies.
  const bool twice = params.duplicate > 0.0 && NextUniform(state) < params.duplicate;
  d.copies = twice ? 2 : 1;
  for (int i = 0; i < d.copies; ++i) {
    std::int64_t release =
        sent_ns + std::max<std::int64_t>(0, ToNs(params.delay + Jitter(params, state)));
    if (!params.reorder && state.any_release) release = std::max(release, state.last_release_ns);
    state.last_release_ns = state.any_release ? std::max(state.last_release_ns, release) : release;
    state.any_release = true;
    d.release_ns[static_cast<std::size_t>(i)] = release;
  }
  return d;
}

int HistogramBin(std::int64_t delay_ns) noexcept {
  if (delay_ns < kHistogramBaseNs) return 0;
  int bin = 1;
  std::int64_t upper = 2 * kHistogramBaseNs;
  while (bin < kHistogramBins - 1 && delay_ns >= upper) {
    ++bin;
    upper *= 2;
  }
  return bin;
}

std::int64_t HistogramLowerEdgeNs(int bin) noexcept {
  if (bin <= 0) return 0;
  return kHistogramBaseNs << (bin - 1);
}

const char* ToString(JitterKind kind) noexcept {
  return kind == JitterKind::kNormal ? "normal" : "uniform";
}
const char* ToString(LossModel model) noexcept {
  return model == LossModel::kGilbertElliott ? "gilbert_elliott" : "independent";
}
bool ParseJitterKind(const std::string& text, JitterKind& kind) {
  if (text == "uniform")
    kind = JitterKind::kUniform;
  else if (text == "normal")
    kind = JitterKind::kNormal;
  else
    return false;
  return true;
}
bool ParseLossModel(const std::string& text, LossModel& model) {
  if (text == "independent")
    model = LossModel::kIndependent;
  else if (text == "gilbert_elliott")
    model = LossModel::kGilbertElliott;
  else
    return false;
  return true;
}

}  // namespace teleop::link
