#include <teleop/core/master_safety.hpp>

#include <algorithm>
#include <cmath>

namespace teleop::core {

namespace {

constexpr double kMaxTimeMs = 1e4;  // 10 s: above it a time is a typo (and could overflow ns).

std::int64_t Ns(double ms) noexcept { return static_cast<std::int64_t>(std::llround(ms * 1e6)); }

bool Finite(const Vec3& v) noexcept {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

// |now - stamp| > stale without overflow (stamps come from the wire: any value).
bool IsStale(std::int64_t stamp, std::int64_t now, std::int64_t stale) noexcept {
  return stamp < now - stale || stamp > now + stale;
}

// seq in (last, last + window]: in order and not a suspicious jump.
// now - stamp <= limit without overflow.
bool WithinAge(std::int64_t stamp, std::int64_t now, std::int64_t limit) noexcept {
  return stamp >= now - limit;
}

MasterCommandVerdict CheckSeq(std::uint64_t seq, std::uint64_t last,
                              std::uint64_t window) noexcept {
  if (seq <= last) return MasterCommandVerdict::kOutOfOrder;
  if (seq - last > window) return MasterCommandVerdict::kSeqJump;
  return MasterCommandVerdict::kAccepted;
}

void Count(MasterSafetyCounters& c, MasterCommandVerdict v) noexcept {
  switch (v) {
    case MasterCommandVerdict::kNonFinite:
      ++c.non_finite;
      break;
    case MasterCommandVerdict::kStale:
      ++c.stale;
      break;
    case MasterCommandVerdict::kOutOfOrder:
      ++c.out_of_order;
      break;
    case MasterCommandVerdict::kSeqJump:
      ++c.seq_jumps;
      break;
    case MasterCommandVerdict::kForeign:
      ++c.foreign;
      break;
    case MasterCommandVerdict::kAccepted:
    case MasterCommandVerdict::kAdopting:
      break;
  }
}

void StartRamp(MasterSafetyState& s, std::int64_t now) noexcept {
  s.ramping = true;
  s.ramp_from = s.output;
  s.ramp_start_ns = now;
  ++s.counters.resumptions;
}

void StartCandidate(MasterSafetyState& s, const MasterCommand& c, std::int64_t now) noexcept {
  s.adopting = true;
  s.candidate_id = c.source_id;
  s.candidate_seq = c.seq;
  s.candidate_answers = c.answers_seq;
  s.candidate_since_ns = now;
  s.candidate_last_ns = now;
}

void AbortCandidate(MasterSafetyState& s) noexcept {
  if (!s.adopting) return;
  s.adopting = false;
  ++s.counters.adoption_aborts;
}

}  // namespace

ProblemList MasterSafetyParams::Validate() const {
  ProblemList p;
  auto time = [&p](double v, const char* key, bool zero_ok) {
    const bool ok = std::isfinite(v) && (zero_ok ? v >= 0.0 : v > 0.0) && v <= kMaxTimeMs;
    p.Require(ok, key, zero_ok ? "a time in [0, 10000] ms" : "a time in (0, 10000] ms", v);
  };
  time(watchdog_ms, "watchdog_ms", false);
  time(fade_ms, "fade_ms", true);
  time(stale_ms, "stale_ms", false);
  time(adoption_ms, "adoption_ms", true);
  time(resume_ramp_ms, "resume_ramp_ms", true);
  time(stall_ms, "stall_ms", false);
  p.Require(std::isfinite(force_limit) && force_limit > 0.0 && force_limit <= 1000.0, "force_limit",
            "a force in (0, 1000] N", force_limit);
  p.Require(seq_window >= 1, "seq_window", "an integer >= 1", static_cast<double>(seq_window));
  p.Append("clock", clock.Validate());
  return p;
}

bool IsStaleCommand(const MasterCommand& c, const ClockEstimate* e, std::int64_t now,
                    std::int64_t stale) noexcept {
  bool judged = false, young = false;
  if (c.answers_stamp_ns != 0) {
    if (c.answers_stamp_ns > now) return true;  // Echoes a state not sent yet.
    judged = true;
    young = WithinAge(c.answers_stamp_ns, now, stale);
  }
  if (e != nullptr && e->valid) {
    const AgeBounds age = PeerStampAge(*e, c.stamp_ns, now);
    if (age.lower_ns < -stale) return true;  // From the future, whatever the offset's error.
    judged = true;
    young = young || age.upper_ns <= stale;
  }
  if (!judged) return IsStale(c.stamp_ns, now, stale);
  return !young;
}

MasterCommandVerdict PrefilterMasterCommand(const MasterSafetyParams& params,
                                            const MasterAdmission& admission,
                                            const MasterCommand& c, std::int64_t now_ns) noexcept {
  if (!Finite(c.force)) return MasterCommandVerdict::kNonFinite;
  if (c.answers_stamp_ns != 0 ? c.answers_stamp_ns > now_ns
                              : IsStale(c.stamp_ns, now_ns, Ns(params.stale_ms))) {
    return MasterCommandVerdict::kStale;
  }
  if (admission.all) return MasterCommandVerdict::kAccepted;
  if (admission.has_source && c.source_id == admission.source_id) {
    return MasterCommandVerdict::kAccepted;
  }
  if (admission.has_candidate && c.source_id == admission.candidate_id) {
    return MasterCommandVerdict::kAccepted;
  }
  return MasterCommandVerdict::kForeign;
}

MasterSafetyOutput StepMasterSafety(const MasterSafetyParams& params, MasterSafetyState& s,
                                    const MasterCommand* commands, std::size_t count,
                                    std::int64_t now) noexcept {
  const std::int64_t watchdog = Ns(params.watchdog_ms);
  const std::int64_t stale = Ns(params.stale_ms);
  MasterSafetyOutput out;

  // A candidate silent for the watchdog time is dropped, so another one may start.
  if (s.adopting && now - s.candidate_last_ns > watchdog) AbortCandidate(s);

  const bool was_alive = s.locked && now - s.last_accepted_ns <= watchdog;
  const std::int64_t previous_accepted_ns = s.last_accepted_ns;
  bool adopted = false;
  std::uint64_t accepted_now = 0;

  for (std::size_t i = 0; i < count; ++i) {
    const MasterCommand& c = commands[i];
    MasterCommandVerdict v = MasterCommandVerdict::kAccepted;
    // The clock estimator follows the locked source while it is alive, else the candidate, else
    // whoever sends; every exchange counts, a stale one too (its long round trip is filtered).
    const bool locked_alive = s.locked && now - s.last_accepted_ns <= watchdog;
    const std::uint32_t clock_source =
        locked_alive ? s.source_id : (s.adopting ? s.candidate_id : c.source_id);
    if (c.source_id == clock_source) {
      if (s.clock_source != clock_source) {
        ResetClockSync(s.clock);
        s.clock_source = clock_source;
      }
      StepClockSync(params.clock, s.clock,
                    {c.answers_stamp_ns, c.answers_receive_ns, c.stamp_ns, c.arrival_ns});
    }
    ClockEstimate estimate;
    if (c.source_id == s.clock_source) estimate = EstimateClock(params.clock, s.clock, now);
    if (!Finite(c.force)) {
      v = MasterCommandVerdict::kNonFinite;
    } else if (IsStaleCommand(c, &estimate, now, stale)) {
      v = MasterCommandVerdict::kStale;
    }
    const bool alive = s.locked && now - s.last_accepted_ns <= watchdog;
    const bool from_locked = s.locked && c.source_id == s.source_id;
    // The source of `c` takes the device: it is locked and `c` is its first command.
    auto adopt = [&] {
      s.locked = true;
      s.source_id = c.source_id;
      s.last_seq = c.seq;
      s.last_accepted_ns = now;
      s.commanded = c.force;
      s.adopting = false;
      ++s.counters.adoptions;
      ++s.counters.accepted;
      ++accepted_now;
      adopted = true;
      out.accepted_index = static_cast<int>(i);
      v = MasterCommandVerdict::kAccepted;
    };
    if (v == MasterCommandVerdict::kAccepted && from_locked) {
      v = CheckSeq(c.seq, s.last_seq, params.seq_window);
    }
    if (v == MasterCommandVerdict::kAccepted && from_locked) {
      // The locked source (alive or back after silence, within its seq window): the command.
      s.last_seq = c.seq;
      s.last_accepted_ns = now;
      s.commanded = c.force;
      AbortCandidate(s);  // The old source is back: no take-over.
      ++s.counters.accepted;
      ++accepted_now;
      out.accepted_index = static_cast<int>(i);
      continue;
    }
    if (!alive && !(from_locked && v != MasterCommandVerdict::kSeqJump)) {
      // No live source: the stream may be a candidate (a new source, or the locked source's id
      // with a seq far ahead, e.g. a restart that kept its id).
      const bool from_candidate = s.adopting && c.source_id == s.candidate_id;
      if (from_candidate) {
        if (v == MasterCommandVerdict::kAccepted || v == MasterCommandVerdict::kSeqJump) {
          v = CheckSeq(c.seq, s.candidate_seq, params.seq_window);
        }
        // A proxy answers each master state once, in order: a stream that answers one twice (a
        // flooder sending many commands per cycle) or an older one is not a proxy.
        if (v == MasterCommandVerdict::kAccepted && c.answers_seq != 0 &&
            c.answers_seq <= s.candidate_answers) {
          v = MasterCommandVerdict::kOutOfOrder;
        }
        if (v != MasterCommandVerdict::kAccepted) {
          AbortCandidate(s);  // An inconsistent stream starts its trial again.
        } else if (now - s.candidate_last_ns > watchdog) {
          AbortCandidate(s);
          StartCandidate(s, c, now);
          v = MasterCommandVerdict::kAdopting;
        } else {
          s.candidate_seq = c.seq;
          s.candidate_answers = c.answers_seq;
          s.candidate_last_ns = now;
          v = MasterCommandVerdict::kAdopting;
          if (now - s.candidate_since_ns >= Ns(params.adoption_ms)) {
            adopt();
          }
        }
      } else if (!s.adopting && (v == MasterCommandVerdict::kAccepted ||
                                 (from_locked && v == MasterCommandVerdict::kSeqJump))) {
        StartCandidate(s, c, now);
        v = MasterCommandVerdict::kAdopting;
        if (params.adoption_ms <= 0.0) {  // No trial asked for: adopt at once.
          adopt();
        }
      } else if (v == MasterCommandVerdict::kAccepted) {
        v = MasterCommandVerdict::kForeign;  // Another candidate is on trial.
      }
    } else if (v == MasterCommandVerdict::kAccepted) {
      v = MasterCommandVerdict::kForeign;  // The locked source is alive.
    }
    Count(s.counters, v);
  }
  if (accepted_now > 1) s.counters.superseded += accepted_now - 1;

  // Watchdog, fade and resumption.
  const bool alive = s.locked && now - s.last_accepted_ns <= watchdog;
  Vec3 force = Vec3::Zero();
  if (alive) {
    const bool stalled =
        accepted_now > 0 && was_alive && now - previous_accepted_ns > Ns(params.stall_ms);
    if (s.status != MasterSafetyStatus::kCommanded || adopted || stalled) StartRamp(s, now);
    s.status = MasterSafetyStatus::kCommanded;
    Vec3 target = s.commanded;
    const double norm = target.stableNorm();
    if (norm > params.force_limit) {
      target *= params.force_limit / norm;
      out.saturated = true;
      ++s.counters.saturations;
    }
    force = target;
    if (s.ramping) {
      const std::int64_t ramp = Ns(params.resume_ramp_ms);
      const std::int64_t into = now - s.ramp_start_ns;
      if (into >= ramp) {
        s.ramping = false;
      } else {
        const double alpha = static_cast<double>(into) / static_cast<double>(ramp);
        force = s.ramp_from + alpha * (target - s.ramp_from);
      }
    }
  } else if (s.locked) {
    if (s.status == MasterSafetyStatus::kCommanded) {
      s.fade_from = s.output;
      ++s.counters.watchdog_trips;
    }
    s.ramping = false;
    const std::int64_t fade = Ns(params.fade_ms);
    const std::int64_t into = now - (s.last_accepted_ns + watchdog);
    const double factor =
        fade > 0 ? std::clamp(1.0 - static_cast<double>(into) / static_cast<double>(fade), 0.0, 1.0)
                 : 0.0;
    force = factor * s.fade_from;
    s.status =
        factor > 0.0 ? MasterSafetyStatus::kWatchdogFading : MasterSafetyStatus::kWatchdogZero;
  } else {
    s.status = MasterSafetyStatus::kWaitingForCommand;
  }

  // Last guard: whatever happened above, the output is finite and within the limit.
  if (!Finite(force)) {
    force = Vec3::Zero();
    ++s.counters.output_guards;
  }
  const double norm = force.stableNorm();
  if (norm > params.force_limit) force *= params.force_limit / norm;
  s.output = force;

  out.force = force;
  out.status = s.status;
  out.ramping = s.ramping;
  out.adopting = s.adopting;
  out.source_id = s.locked ? s.source_id : 0;
  out.candidate_id = s.adopting ? s.candidate_id : 0;
  out.last_command_seq = s.locked ? s.last_seq : 0;
  out.admission.all = !alive && !s.adopting;
  out.admission.has_source = s.locked;
  out.admission.source_id = s.source_id;
  out.admission.has_candidate = s.adopting;
  out.admission.candidate_id = s.candidate_id;
  out.clock = EstimateClock(params.clock, s.clock, now);
  out.clock_source = out.clock.valid ? s.clock_source : 0;
  return out;
}

}  // namespace teleop::core
