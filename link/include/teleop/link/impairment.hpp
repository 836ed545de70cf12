#pragma once
// The impairment model of one direction of an emulated network link (docs/link.md): one-way
// delay, bounded jitter, independent or bursty (Gilbert-Elliott) loss, reordering on/off,
// duplication and a bandwidth cap with a tail-drop queue. Params / State / Step: Impair() gives
// each sample an absolute release time (or a drop) from the sample's arrival time and size, with
// a seeded generator of its own (xoshiro256**), so a run is reproducible bit for bit. Pure:
// no DDS, no I/O, no allocation; times are CLOCK_MONOTONIC ns of whoever calls it.

#include <teleop/core/types.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace teleop::link {

enum class JitterKind : std::uint8_t {
  kUniform = 0,  ///< x ~ U[-j, j].
  kNormal = 1,   ///< x ~ N(0, j^2) truncated to [-3 j, 3 j] (redrawn outside).
};
enum class LossModel : std::uint8_t {
  kIndependent = 0,     ///< Each sample lost with probability `loss`.
  kGilbertElliott = 1,  ///< Two-state Markov chain: a Bad state loses every sample, Good none.
};

/// Bound of the normal jitter in standard deviations.
constexpr double kNormalJitterBound = 3.0;
/// Most copies Impair() makes of one sample (the original and one duplicate).
constexpr int kMaxCopies = 2;

/// One direction of a link. SI units: s, bytes, bytes/s.
struct ImpairmentParams {
  double delay = 0.0;   ///< d, one-way propagation delay, s, in [0, 60].
  double jitter = 0.0;  ///< j, s, in [0, 60]: uniform half-width, or normal standard deviation.
  JitterKind jitter_kind = JitterKind::kUniform;
  double loss = 0.0;  ///< Stationary loss rate L, in [0, 1] (Gilbert-Elliott: see burst_length).
  LossModel loss_model = LossModel::kIndependent;
  /// Gilbert-Elliott: mean length b of a loss burst, samples, >= 1. The chain's transition
  /// probabilities are r = P(Bad -> Good) = 1 / b and p = P(Good -> Bad) = L r / (1 - L), so
  /// L <= b / (1 + b) (p <= 1).
  double burst_length = 1.0;
  bool reorder = false;    ///< false: a sample is never released before an earlier one.
  double duplicate = 0.0;  ///< Probability of a second copy, in [0, 1].
  double bandwidth = 0.0;  ///< Serialisation rate, bytes/s; 0: unlimited (no queue).
  /// With a bandwidth: a sample that would find more than this many bytes queued ahead of it
  /// (plus its own) is dropped (tail drop), bytes, > 0.
  double queue_bytes = 65536.0;

  /// Every problem with key (the member's name), expected and found value.
  core::ProblemList Validate() const;
};

/// Why a sample was not released.
enum class Drop : std::uint8_t { kNone = 0, kLoss = 1, kQueueFull = 2 };

/// The preallocated state of one direction: generator, loss chain, queue, order.
struct ImpairmentState {
  std::array<std::uint64_t, 4> rng{};  ///< xoshiro256** state (never all zero).
  bool bad = false;                    ///< Gilbert-Elliott chain in the Bad state.
  std::int64_t busy_until_ns = 0;      ///< End of the serialisation of the last queued sample.
  std::int64_t last_release_ns = 0;    ///< Latest release given (reorder off: a floor).
  bool any_release = false;
};

/// A fresh state whose generator is seeded from `seed` (splitmix64), for any seed (0 included).
ImpairmentState MakeImpairmentState(std::uint64_t seed) noexcept;

/// What happens to one sample.
struct Decision {
  int copies = 0;  ///< 0: dropped (see drop), 1, or 2 (a duplicate).
  Drop drop = Drop::kNone;
  std::array<std::int64_t, kMaxCopies> release_ns{};  ///< Absolute release times, ns.
};

/// The step: a sample of `bytes` arriving at `arrival_ns` (non-decreasing from call to call).
///   queue:   t_s = max(t_a, t_busy) + bytes / B; tail drop when (t_busy - t_a) B + bytes > Q;
///   loss:    independent (P = L) or the chain's state after one transition;
///   delay:   t_r = t_s + max(0, d + x), x the jitter (t_s = t_a without a bandwidth);
///   order:   reorder off: t_r = max(t_r, previous t_r);
///   copies:  with probability `duplicate` a second copy with its own jitter, same rules.
/// noexcept, no allocation; `params` must be valid.
Decision Impair(const ImpairmentParams& params, ImpairmentState& state, std::int64_t arrival_ns,
                std::size_t bytes) noexcept;

/// Uniform in [0, 1) from the state's generator (53 random bits).
double NextUniform(ImpairmentState& state) noexcept;
/// Standard normal (Box-Muller, no cached second value).
double NextNormal(ImpairmentState& state) noexcept;

/// The Gilbert-Elliott transition probabilities of `params`: p = P(Good -> Bad), r = P(Bad ->
/// Good). Stationary loss p / (p + r) = L, mean burst 1 / r = b.
struct GilbertElliott {
  double p = 0.0;
  double r = 1.0;
};
GilbertElliott GilbertElliottOf(const ImpairmentParams& params) noexcept;

/// Delay histogram of the link's statistics: bin 0 holds [0, 10 us), bin k >= 1 holds
/// [10 us 2^(k-1), 10 us 2^k); the last bin is open (>= 10 us 2^(kHistogramBins-2) ~ 42 s).
constexpr int kHistogramBins = 24;
constexpr std::int64_t kHistogramBaseNs = 10'000;
int HistogramBin(std::int64_t delay_ns) noexcept;
/// Lower edge of bin `bin`, ns.
std::int64_t HistogramLowerEdgeNs(int bin) noexcept;

const char* ToString(JitterKind kind) noexcept;
const char* ToString(LossModel model) noexcept;
/// "uniform" / "normal"; false when unknown.
bool ParseJitterKind(const std::string& text, JitterKind& kind);
/// "independent" / "gilbert_elliott"; false when unknown.
bool ParseLossModel(const std::string& text, LossModel& model);

}  // namespace teleop::link
