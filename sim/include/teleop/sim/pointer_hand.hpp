#pragma once
// The pointer of `teleop view` as the simulated operator's hand (docs/view.md, "Drive it with
// the mouse"): while a fresh, finite, active OperatorInput is held, the hand force on the
// simulated master is the spring-damper f_h = k (p_target - x_m) - b xdot_m, k and b clamped to
// the maxima below and |f_h| to force_limit; otherwise the scripted operator's hand acts (it
// resumes max_age_ns after the last sample). The page's clutch (OperatorInput.clutch) is held
// while the newest sample is fresh and says so (PointerClutch): a page that stops sending lets
// go of it as a hand leaves a button. Pure: no I/O, no allocation.

#include <teleop/core/types.hpp>

#include <cstdint>

namespace teleop::sim {

struct PointerHandParams {
  std::int64_t max_age_ns = 200'000'000;  ///< A sample older (or this far ahead) is ignored, ns.
  double max_stiffness = 200.0;           ///< k is clamped into [0, max_stiffness], N/m.
  double max_damping = 5.0;               ///< b is clamped into [0, max_damping], N s/m.
  double force_limit = 2.0;               ///< |f_h| is clipped to this, N (master.force_limit).
  core::ProblemList Validate() const;
};

/// The newest pointer sample (OperatorInput) as the master holds it.
struct PointerSample {
  bool received = false;                   ///< False until the first sample.
  std::int64_t stamp_ns = 0;               ///< CLOCK_MONOTONIC of the sender, ns.
  core::Vec3 target = core::Vec3::Zero();  ///< m.
  double stiffness = 0.0;                  ///< N/m.
  double damping = 0.0;                    ///< N s/m.
  bool active = false;
  bool clutch = false;  ///< The page holds the clutch (buttons bit 0).
};

enum class PointerVerdict : std::uint8_t {
  kNone = 0,       ///< No sample yet: scripted hand.
  kReleased = 1,   ///< The latest sample says the pointer let go: scripted hand.
  kStale = 2,      ///< Older than max_age_ns (or too far in the future): scripted hand.
  kNonFinite = 3,  ///< A non-finite target, k or b: scripted hand.
  kDriving = 4,    ///< The pointer's spring is the hand.
};

struct PointerHandOutput {
  PointerVerdict verdict = PointerVerdict::kNone;
  core::Vec3 force = core::Vec3::Zero();  ///< N; zero unless kDriving.
  bool clamped = false;                   ///< k, b or |f_h| was limited.
};

/// Hand force of the pointer at `now_ns` on a master at `position` (m) moving at `velocity`
/// (m/s). Never allocates.
PointerHandOutput PointerHandForce(const PointerHandParams& params, const PointerSample& sample,
                                   std::int64_t now_ns, const core::Vec3& position,
                                   const core::Vec3& velocity) noexcept;

/// True when the page holds the clutch at `now_ns`: a received sample with `clutch` set, no
/// further than max_age_ns from now (the pointer's own freshness rule). Never allocates.
bool PointerClutch(const PointerHandParams& params, const PointerSample& sample,
                   std::int64_t now_ns) noexcept;

}  // namespace teleop::sim
