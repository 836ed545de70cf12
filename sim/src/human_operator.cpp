#include <teleop/sim/human_operator.hpp>

#include <teleop/core/constants.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace teleop::sim {
namespace {
using teleop::core::kPi;
using teleop::core::kTwoPi;
constexpr int kPathSamples = 600;
constexpr double kMatchWindow = 0.05;  // m of arc length: the operator's own sliding window.
constexpr int kPathSmoothing = 30;     // Samples (5 % of s) a path memory update is smoothed over.
constexpr double kSlowestReferenceSpeed = 0.01;  // m/s: the speed sense's floor.

/// Causal inference (Koerding et al. 2007), its Gaussian kernel: how plausible a discrepancy of
/// squared size `squared` is when the errors that could explain it have variance `variance`;
/// 1 at no discrepancy.
double Plausibility(double squared, double variance) {
  return variance > 0.0 ? std::exp(-0.5 * squared / variance) : (squared > 0.0 ? 0.0 : 1.0);
}

double Wrap(double ds, bool closed) { return closed ? ds - std::round(ds) : ds; }

/// The reference's samples at s = i / kPathSamples (the last left out of a closed curve), m.
std::vector<core::Vec3> SampleReference(const core::Curve& reference) {
  const int last = reference.IsClosed() ? kPathSamples - 1 : kPathSamples;
  std::vector<core::Vec3> points;
  points.reserve(last + 1);
  for (int i = 0; i <= last; ++i) points.push_back(reference.Position(double(i) / kPathSamples));
  return points;
}

/// The operator's path model at the same s as `truth` (SampleReference). A remembered path is
/// the reference scaled about its centroid by exp(path_memory_scale N(0, 1)), shifted by a random
/// vector of RMS length path_memory_shift (both for a haptics-only student, `as_a_whole`), plus a
/// smooth random displacement across the path of RMS path_memory_error (three spatial modes per
/// axis). Any other intention's model is the reference itself.
std::vector<core::Vec3> BuildPathModel(const core::Curve& reference,
                                       const std::vector<core::Vec3>& truth, bool remembered,
                                       bool as_a_whole, const HumanOperatorParams& params,
                                       std::mt19937_64& random) {
  std::normal_distribution<double> normal(0.0, 1.0);
  const bool closed = reference.IsClosed();
  // Memory error: a smooth random displacement across the path, three modes per axis.
  core::Vec3 amplitude[3], phase[3];
  for (int k = 0; k < 3; ++k) {
    for (int axis = 0; axis < 3; ++axis) {
      amplitude[k][axis] = normal(random) / (k + 1.0);
      phase[k][axis] = kTwoPi * std::uniform_real_distribution<double>(0.0, 1.0)(random);
    }
  }
  if (!remembered) return truth;
  const std::size_t count = truth.size();
  std::vector<core::Vec3> displacement;
  displacement.reserve(count);
  double sum_squares = 0.0;
  core::Vec3 centroid = core::Vec3::Zero();
  for (std::size_t i = 0; i < count; ++i) {
    const double s = static_cast<double>(i) / kPathSamples;
    core::Vec3 d = core::Vec3::Zero();
    for (int k = 0; k < 3; ++k) {
      const double frequency = closed ? kTwoPi * (k + 1) : kPi * (k + 1);
      for (int axis = 0; axis < 3; ++axis) {
        d[axis] += amplitude[k][axis] * std::sin(frequency * s + phase[k][axis]);
      }
    }
    const core::Vec3 tangent = reference.Tangent(s);
    d -= d.dot(tangent) * tangent;
    displacement.push_back(d);
    sum_squares += d.squaredNorm();
    centroid += truth[i];
  }
  centroid /= static_cast<double>(count);
  const double scale =
      sum_squares > 0.0 ? params.path_memory_error / std::sqrt(sum_squares / count) : 0.0;
  // The haptics-only student's memory as a whole (drawn after the shape, so that the shape's
  // draws are those of any other remembering operator).
  double size = 1.0;
  core::Vec3 shift = core::Vec3::Zero();
  if (as_a_whole) {
    size = std::exp(params.path_memory_scale * normal(random));
    for (int axis = 0; axis < 3; ++axis) {
      shift[axis] = params.path_memory_shift / std::sqrt(3.0) * normal(random);
    }
  }
  std::vector<core::Vec3> points;
  points.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    points.push_back(centroid + size * (truth[i] - centroid) + shift + scale * displacement[i]);
  }
  return points;
}
}  // namespace

HumanOperator::HumanOperator(const HumanOperatorParams& params, OperatorTask task,
                             std::uint64_t seed)
    : params_(params),
      task_(std::move(task)),
      random_(seed),
      path_model_(core::LineSegment(core::Vec3::Zero(), core::Vec3::UnitX())) {
  params_.Validate();
  if (!task_.reference) {
    throw core::ParameterError({"task.reference: expected a guidance field, found none"});
  }
  core::ProblemList p;
  p.Require(std::isfinite(task_.expected_drag) && task_.expected_drag >= 0.0, "task.expected_drag",
            "a finite drag >= 0 N s/m", task_.expected_drag);
  p.Require(std::isfinite(task_.expected_mass) && task_.expected_mass >= 0.0, "task.expected_mass",
            "a finite mass >= 0 kg", task_.expected_mass);
  p.Require(!task_.haptics_only || task_.intention == Intention::kRememberedPath,
            "task.haptics_only", "only with the remembered-path intention",
            static_cast<int>(task_.intention));
  p.ThrowIfAny();
  const bool remembered = task_.intention == Intention::kRememberedPath;
  const core::Curve& reference = task_.reference->curve();
  truth_points_ = SampleReference(reference);
  model_points_ =
      BuildPathModel(reference, truth_points_, remembered, task_.haptics_only, params_, random_);
  offset_sum_.assign(model_points_.size(), core::Vec3::Zero());
  offset_count_.assign(model_points_.size(), 0);
  RebuildPathModel(reference.IsClosed());
  stiffness_across_ = task_.guided ? params_.relaxed_stiffness : params_.hand_stiffness;
  const std::size_t bins = static_cast<std::size_t>(params_.memory_bins);
  memory_.assign(bins, params_.comfortable_speed);
  seen_.assign(bins, 0);
  if (remembered) {
    // Remembered speed: the demonstrated one with a global and a smooth relative error.
    const double global = params_.speed_memory_error / std::sqrt(2.0) * normal_(random_);
    const double a = params_.speed_memory_error / std::sqrt(2.0) * normal_(random_);
    const double phase = kTwoPi * std::uniform_real_distribution<double>(0.0, 1.0)(random_);
    const core::Curve& curve = task_.reference->curve();
    for (std::size_t b = 0; b < bins; ++b) {
      const double s = (b + 0.5) / static_cast<double>(bins);
      const double v = task_.reference->speed().At(s, curve.Position(s));
      memory_[b] =
          std::max(0.0, v * (1.0 + global + std::sqrt(2.0) * a * std::sin(kTwoPi * s + phase)));
    }
  } else if (task_.intention == Intention::kVisualProfile) {
    std::fill(memory_.begin(), memory_.end(), 0.0);
  }
}

std::size_t HumanOperator::Bin(double s) const {
  const double bins = static_cast<double>(memory_.size());
  const double index = std::floor(std::clamp(s, 0.0, 1.0) * bins);
  return static_cast<std::size_t>(std::min(index, bins - 1.0));
}

double HumanOperator::RememberedSpeed(double s) const {
  const double bins = static_cast<double>(memory_.size());
  const double x = std::clamp(s, 0.0, 1.0) * bins - 0.5;
  if (x <= 0.0) return memory_.front();
  if (x >= bins - 1.0) return memory_.back();
  const std::size_t i = static_cast<std::size_t>(x);
  const double w = x - static_cast<double>(i);
  return (1.0 - w) * memory_[i] + w * memory_[i + 1];
}

const core::Vec3& HumanOperator::Delayed(const std::vector<core::Vec3>& ring,
                                         std::size_t steps) const {
  const std::size_t size = ring.size();
  return ring[(head_ + size - steps) % size];
}

void HumanOperator::BeginTrial(const core::Vec3& hand_position, double dt) {
  dt_ = dt;
  haptic_steps_ = static_cast<std::size_t>(std::lround(params_.haptic_delay / dt));
  visual_steps_ = static_cast<std::size_t>(std::lround(params_.visual_delay / dt));
  // One more than the haptic delay: the delayed acceleration needs the sample before it.
  const std::size_t size = std::max(haptic_steps_ + 1, visual_steps_) + 1;
  ring_position_.assign(size, hand_position);
  ring_velocity_.assign(size, core::Vec3::Zero());
  ring_force_.assign(size, core::Vec3::Zero());
  head_ = 0;
  x_eq_ = hand_position;
  u_.setZero();
  offset_.setZero();
  for (int axis = 0; axis < 3; ++axis) {
    tremor_phase_[axis] = kTwoPi * std::uniform_real_distribution<double>(0.0, 1.0)(random_);
    noise_[axis] = normal_(random_);
  }
  last_force_.setZero();
  unexpected_along_ = 0.0;
  unexpected_across_.setZero();
  speed_error_state_ = params_.speed_error * normal_(random_);
  // A student is placed at the start of the path it remembers (and told so); the others find
  // themselves on the path they see or know.
  s_predicted_ = s_delayed_ = task_.haptics_only ? 0.0 : path_model_.Closest(hand_position).s;
  std::fill(offset_sum_.begin(), offset_sum_.end(), core::Vec3::Zero());
  std::fill(offset_count_.begin(), offset_count_.end(), 0);
  // Cue combination (Ernst & Banks 2002): the weight of the haptic cue against the memory is
  // the memory's variance over the sum of both. The student knows how reliable its memory is:
  // the ideal observer's assumption, with the memory's actual error across the path.
  memory_sd_ = PathMemoryError();
  const double cue_variance = params_.haptic_position_sd * params_.haptic_position_sd;
  cue_weight_ =
      task_.haptics_only ? memory_sd_ * memory_sd_ / (memory_sd_ * memory_sd_ + cue_variance) : 1.0;
  const double sme = params_.speed_memory_error, se = params_.speed_error;
  speed_cue_weight_ = !task_.haptics_only ? 1.0
                      : sme > 0.0         ? sme * sme / (sme * sme + se * se)
                                          : 0.0;
  s_visual_ = task_.reference->Evaluate(hand_position).s;
  time_ = 0.0;
  end_reached_at_ = -1.0;
  pause_until_ = -1.0;
  paused_once_ = false;
}

void HumanOperator::RebuildPathModel(bool closed) {
  path_model_ = core::Polyline(model_points_, closed);
  // Each sample's normalised arc length along the model (the Polyline's parameter), closing
  // segment included for a closed curve.
  const std::size_t n = model_points_.size();
  model_arc_.assign(closed ? n + 1 : n, 0.0);
  for (std::size_t i = 1; i < model_arc_.size(); ++i) {
    model_arc_[i] = model_arc_[i - 1] + (model_points_[i % n] - model_points_[i - 1]).norm();
  }
  const double total = model_arc_.back();
  if (total > 0.0) {
    for (double& a : model_arc_) a /= total;
  }
}

double HumanOperator::PathMemoryError() const {
  // RMS over the memory's samples of the distance to the nearest point of the reference, within
  // a tenth of the path either side (so a memory shifted by a turn is not matched to the next).
  const int n = static_cast<int>(truth_points_.size());
  const int window = n / 10;
  double sum_squares = 0.0;
  for (int i = 0; i < n; ++i) {
    double nearest = std::numeric_limits<double>::infinity();
    for (int j = std::max(0, i - window); j < std::min(n - 1, i + window); ++j) {
      const core::Vec3 a = truth_points_[j], ab = truth_points_[j + 1] - a;
      const double t = std::clamp((model_points_[i] - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      nearest = std::min(nearest, (model_points_[i] - a - t * ab).squaredNorm());
    }
    sum_squares += nearest;
  }
  return std::sqrt(sum_squares / n);
}

void HumanOperator::EndTrial() {
  ++trials_;
  if (task_.intention == Intention::kVisualProfile) memory_ready_ = true;
  if (!task_.haptics_only || params_.learning_rate <= 0.0) return;
  // The path memory learns the trusted shift of the intended path (the student's posterior of
  // where the path is), by learning_rate per pass, smoothed over +-kPathSmoothing samples, only
  // where the student passed.
  const int n = static_cast<int>(model_points_.size());
  const bool closed = path_model_.IsClosed();
  std::vector<core::Vec3> step(model_points_.size(), core::Vec3::Zero());
  bool moved = false;
  for (int i = 0; i < n; ++i) {
    if (offset_count_[i] == 0) continue;
    core::Vec3 sum = core::Vec3::Zero();
    int weight = 0;
    for (int k = -kPathSmoothing; k <= kPathSmoothing; ++k) {
      int j = i + k;
      if (closed) j = (j % n + n) % n;
      if (j < 0 || j >= n || offset_count_[j] == 0) continue;
      sum += offset_sum_[j] / offset_count_[j];
      ++weight;
    }
    step[i] = params_.learning_rate * sum / weight;
    moved = true;
  }
  if (!moved) return;
  for (int i = 0; i < n; ++i) model_points_[i] += step[i];
  RebuildPathModel(closed);
}

core::Vec3 HumanOperator::Step(const core::Vec3& master_position,
                               const core::Vec3& master_velocity) noexcept {
  const double dt = dt_;
  time_ += dt;
  ring_position_[head_] = master_position;
  ring_velocity_[head_] = master_velocity;
  ring_force_[head_] = last_force_;
  const core::Vec3& p_delayed = Delayed(ring_position_, haptic_steps_);
  const core::Vec3& v_delayed = Delayed(ring_velocity_, haptic_steps_);
  const core::Vec3& f_delayed = Delayed(ring_force_, haptic_steps_);
  // Forward model: where the hand is now, from what proprioception reported haptic_delay ago.
  const core::Vec3 x_hat = p_delayed + params_.haptic_delay * v_delayed;
  const bool closed = path_model_.IsClosed();
  const double length = path_model_.Length();
  const core::CurvePoint predicted = path_model_.ClosestInWindow(x_hat, s_predicted_, kMatchWindow);
  const core::CurvePoint felt = path_model_.ClosestInWindow(p_delayed, s_delayed_, kMatchWindow);
  const core::Vec3& tangent = predicted.tangent;

  // Learning along the path, per pass over a memory bin (docs/operator.md, "Learning").
  const double advance = Wrap(felt.s - s_delayed_, closed) * length;
  if (advance > 0.0) {
    const std::size_t b = Bin(felt.s);
    const double executed = v_delayed.norm();
    const double bin_length = length / static_cast<double>(memory_.size());
    const double fraction = std::min(1.0, params_.learning_rate * advance / bin_length);
    if (task_.intention == Intention::kVisualProfile) {
      // Error-based: the memory is the speed to command at s, corrected by the error seen on
      // the display (v_d against the executed trace; Thoroughman & Shadmehr 2000). It starts
      // as the displayed v_d, the command of the first trial.
      const double displayed = task_.reference->speed().At(felt.s, felt.position);
      if (!seen_[b]) {
        memory_[b] = displayed;
        seen_[b] = 1;
      }
      memory_[b] = std::max(0.0, memory_[b] + fraction * (displayed - executed));
    } else if (task_.haptics_only) {
      // The haptics-only student keeps the speed it remembers (docs/operator.md, "A haptics-only
      // student": a rule learning the trusted speed cue was tried and integrated the drag-only
      // internal model's misreading of the tool's inertia, trial after trial).
    } else {
      // Use-dependent: the memory drifts towards the executed speed (Diedrichsen et al. 2010).
      memory_[b] += fraction * (executed - memory_[b]);
    }
    if (task_.haptics_only) {
      // The same for the path: file the trusted shift of the intended path under the sample the
      // student believed it was at; EndTrial() learns it.
      const auto at = std::lower_bound(model_arc_.begin(), model_arc_.end(), felt.s);
      std::size_t i = static_cast<std::size_t>(at - model_arc_.begin());
      if (i == model_arc_.size() || (i > 0 && felt.s - model_arc_[i - 1] < *at - felt.s)) --i;
      if (closed && i == model_arc_.size() - 1) i = 0;  // The closing point is sample 0.
      offset_sum_[i] += offset_;
      ++offset_count_[i];
    }
  }
  s_delayed_ = felt.s;
  s_predicted_ = predicted.s;

  // Slow relative error of the produced speed (Ornstein-Uhlenbeck).
  const double decay = std::exp(-dt / params_.speed_error_time);
  speed_error_state_ = decay * speed_error_state_ +
                       params_.speed_error * std::sqrt(1.0 - decay * decay) * normal_(random_);

  // The operator anticipates its own execution lag (the first-order lag of its command).
  const double execution_lag = 1.0 / (kTwoPi * params_.bandwidth);
  const double s_ahead = s_predicted_ + v_delayed.norm() * execution_lag / length;
  const double s_lookup = closed ? s_ahead - std::floor(s_ahead) : std::min(s_ahead, 1.0);
  double source;
  if (task_.intention == Intention::kVisualProfile) {
    const core::Vec3& p_seen = Delayed(ring_position_, visual_steps_);
    const core::Vec3& v_seen = Delayed(ring_velocity_, visual_steps_);
    // Forward model over the visual delay and the operator's own execution lag.
    const core::GuidanceSample shown = task_.reference->EvaluateNear(
        p_seen + (params_.visual_delay + execution_lag) * v_seen, s_visual_);
    s_visual_ = shown.s;
    source = memory_ready_ ? (1.0 - params_.memory_weight) * shown.speed +
                                 params_.memory_weight * RememberedSpeed(s_lookup)
                           : shown.speed;
  } else {
    source = RememberedSpeed(s_lookup);
  }
  source *= std::max(0.0, 1.0 + speed_error_state_);
  if (task_.pause_at >= 0.0 && !paused_once_ && s_predicted_ >= task_.pause_at) {
    paused_once_ = true;
    pause_until_ = time_ + task_.pause_duration;
  }
  if (time_ < pause_until_) source = 0.0;
  if (!closed && s_predicted_ >= 1.0 - 1e-3) {  // The end of the path: stop.
    source = 0.0;
    if (end_reached_at_ < 0.0) end_reached_at_ = time_;
  }

  // Haptic following: forces the operator did not expect move its intention (guidance yield).
  const double blend = -std::expm1(-kTwoPi * params_.bandwidth * dt);
  // The force its internal model of the tool expects: inertia (when modelled) and drag.
  const core::Vec3 inertial =
      task_.expected_mass * (v_delayed - Delayed(ring_velocity_, haptic_steps_ + 1)) / dt;
  const core::Vec3 felt_force = f_delayed - inertial;
  const double along = felt_force.dot(tangent);
  const double expected = task_.expected_drag * v_delayed.dot(tangent);
  unexpected_along_ += blend * ((along - expected) - unexpected_along_);
  const core::Vec3 across = felt_force - along * tangent;
  unexpected_across_ += blend * (across - unexpected_across_);
  const double yield_admittance = params_.guidance_yield / params_.hand_damping;
  // Along the path: the speed change the unexpected force suggests, weighed against the speed
  // memory by reliability and by how plausible it is (causal inference): a suggestion far outside
  // what the memory's and the speed sense's errors explain is resisted, not followed.
  const double suggested = yield_admittance * unexpected_along_;
  double speed_trust = 1.0;
  if (task_.haptics_only) {
    const double reference_speed = std::max(RememberedSpeed(s_lookup), kSlowestReferenceSpeed);
    const double sme = params_.speed_memory_error, se = params_.speed_error;
    const double variance = (sme * sme + se * se) * reference_speed * reference_speed;
    speed_trust = speed_cue_weight_ * Plausibility(suggested * suggested, variance);
  }
  const double v_cmd = std::max(0.0, source - speed_trust * suggested);
  // Across the path the operator shifts its intended path by the displacement the felt force
  // stands for (f / K_perp), within its path-correction time (slow enough for the haptic delay).
  // The haptics-only student fuses that cue with its memory (docs/operator.md): the cue says the
  // path lies at c = a - f_perp / K_perp from the memory, the fused estimate is w p c, and the
  // offset relaxes to it at rate Y / T_path (w p = 1: the integrator of the other operators).
  // What it resists it also holds against: its grip across the path stiffens from
  // relaxed_stiffness towards hand_stiffness by (1 - p).
  const double rate = params_.guidance_yield * dt / params_.path_correction_time;
  double stiffness_across = stiffness_across_;
  if (task_.haptics_only) {
    const core::Vec3 cue = offset_ - unexpected_across_ / std::max(stiffness_across_, 1.0);
    const double sd_h = params_.haptic_position_sd;
    const double plausible = Plausibility(cue.squaredNorm(), memory_sd_ * memory_sd_ + sd_h * sd_h);
    stiffness_across =
        stiffness_across_ +
        (1.0 - plausible) * std::max(0.0, params_.hand_stiffness - stiffness_across_);
    offset_ += rate * (cue_weight_ * plausible * cue - offset_);
  } else {
    offset_ -= rate * unexpected_across_ / std::max(stiffness_across_, 1.0);
  }
  offset_ -= offset_.dot(tangent) * tangent;  // A shift of the path is across it.
  resisting_ = stiffness_across - stiffness_across_;
  core::Vec3 correction = predicted.position + offset_ - x_hat;
  // Across the path only, for an operator who sees or knows it. The haptics-only student keeps
  // the part along it too: nonzero only when its hand has run past the matched point at the edge
  // of its window (it lost its place), and then it returns to where it believes the path is,
  // rather than running off along a frozen tangent.
  if (!task_.haptics_only) {
    correction -= correction.dot(tangent) * tangent;
  }
  const core::Vec3 wanted = v_cmd * tangent + correction / params_.path_correction_time;
  u_ += blend * (wanted - u_);
  x_eq_ += dt * u_;

  // Physiological tremor: a narrow-band oscillation (phase diffusion) per axis.
  core::Vec3 tremor;
  const double diffusion = std::sqrt(kTwoPi * params_.tremor_bandwidth * dt);
  for (int axis = 0; axis < 3; ++axis) {
    tremor_phase_[axis] += kTwoPi * params_.tremor_frequency * dt + diffusion * normal_(random_);
    tremor[axis] = std::sqrt(2.0) * params_.tremor_amplitude * std::sin(tremor_phase_[axis]);
  }
  tremor_phase_ = tremor_phase_.unaryExpr([](double a) { return std::fmod(a, kTwoPi); });
  // Signal-dependent force noise, band-limited.
  const double keep = std::exp(-kTwoPi * params_.force_noise_cutoff * dt);
  const double fresh = std::sqrt(1.0 - keep * keep);
  for (int axis = 0; axis < 3; ++axis)
    noise_[axis] = keep * noise_[axis] + fresh * normal_(random_);
  const core::Vec3 stretch = x_eq_ + tremor - master_position;
  const core::Vec3 stretch_along = stretch.dot(tangent) * tangent;
  const core::Vec3 impedance = params_.hand_stiffness * stretch_along +
                               stiffness_across * (stretch - stretch_along) +
                               params_.hand_damping * (u_ - master_velocity);
  const core::Vec3 force =
      impedance +
      (params_.force_noise_floor + params_.force_noise_fraction * impedance.norm()) * noise_;
  last_force_ = force;
  head_ = (head_ + 1) % ring_position_.size();
  return force;
}

}  // namespace teleop::sim
