#include <teleop/sim/metrics.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace teleop::sim {

double SpeedMatchingError(const std::vector<double>& x, const std::vector<double>& speed,
                          const std::function<double(double)>& desired_speed, double x0,
                          double xf) {
  if (x.size() != speed.size()) {
    throw std::invalid_argument("SpeedMatchingError: expected as many speeds as positions, found " +
                                std::to_string(speed.size()) + " and " + std::to_string(x.size()));
  }
  if (!(x0 < xf)) throw std::invalid_argument("SpeedMatchingError: expected x0 < xf");
  double error = 0.0;
  double reached = x0;
  for (std::size_t i = 1; i < x.size(); ++i) {
    const double xa = x[i - 1], xb = x[i];
    if (xa == xb) continue;
    const double lo = std::max(std::min(xa, xb), x0);
    const double hi = std::min(std::max(xa, xb), xf);
    if (hi <= lo) continue;
    reached = std::max(reached, hi);
    auto user = [&](double at) {
      return speed[i - 1] + (speed[i] - speed[i - 1]) * (at - xa) / (xb - xa);
    };
    auto integrand = [&](double at) { return std::abs(desired_speed(at) - user(at)); };
    const double mid = 0.5 * (lo + hi);
    error += (hi - lo) / 6.0 * (integrand(lo) + 4.0 * integrand(mid) + integrand(hi));
  }
  // Never reached: the user's speed there is zero. Simpson over a fine grid.
  if (reached < xf) {
    const int n = 200;
    const double h = (xf - reached) / n;
    double sum = 0.0;
    for (int k = 0; k <= n; ++k) {
      const double w = (k == 0 || k == n) ? 1.0 : (k % 2 == 1 ? 4.0 : 2.0);
      sum += w * std::abs(desired_speed(reached + k * h));
    }
    error += sum * h / 3.0;
  }
  return error;
}

TrajectoryErrors TrajectoryMatchingErrors(const core::GuidanceField& reference,
                                          const std::vector<MotionSample>& motion) {
  if (motion.size() < 2) {
    throw std::invalid_argument("TrajectoryMatchingErrors: expected at least 2 samples, found " +
                                std::to_string(motion.size()));
  }
  TrajectoryErrors errors;
  double s_hint = 0.0;
  double previous_distance = 0.0, previous_speed_error = 0.0;
  for (std::size_t i = 0; i < motion.size(); ++i) {
    const core::GuidanceSample g = i == 0 ? reference.Evaluate(motion[i].position)
                                          : reference.EvaluateNear(motion[i].position, s_hint);
    s_hint = g.s;
    const double distance = (g.closest - motion[i].position).norm();
    const double speed_error = std::abs(g.speed - motion[i].velocity.norm());
    if (i > 0) {
      const double dt = motion[i].time - motion[i - 1].time;
      errors.position += 0.5 * dt * (distance + previous_distance);
      errors.speed += 0.5 * dt * (speed_error + previous_speed_error);
    }
    previous_distance = distance;
    previous_speed_error = speed_error;
  }
  errors.duration = motion.back().time - motion.front().time;
  const double integrated_distance = errors.position;
  if (errors.duration > 0.0) errors.position /= errors.duration;
  errors.final_s = s_hint;
  errors.position_completed = errors.position;
  errors.speed_completed = errors.speed;
  const core::Curve& curve = reference.curve();
  constexpr double kEndTolerance = 1e-3;
  if (curve.IsClosed() || s_hint >= 1.0 - kEndTolerance) return errors;
  errors.finished = false;
  // The rest from final_s to 1, the user at rest at its last position (midpoint rule).
  constexpr int kRestSteps = 400;
  constexpr double kSlowest = 1e-3;  // m/s
  const double length = curve.Length();
  const double ds = (1.0 - s_hint) / kRestSteps;
  double rest_time = 0.0, rest_distance = 0.0;
  for (int k = 0; k < kRestSteps; ++k) {
    const double s = s_hint + (k + 0.5) * ds;
    const core::Vec3 p = curve.Position(s);
    const double dt = length * ds / std::max(reference.speed().At(s, p), kSlowest);
    rest_time += dt;
    rest_distance += dt * (p - motion.back().position).norm();
  }
  errors.position_completed = (integrated_distance + rest_distance) / (errors.duration + rest_time);
  errors.speed_completed = errors.speed + length * (1.0 - s_hint);
  return errors;
}

MeanStd Summarise(const std::vector<double>& values) {
  MeanStd result;
  if (values.empty()) return result;
  for (double v : values) result.mean += v;
  result.mean /= static_cast<double>(values.size());
  if (values.size() > 1) {
    double sum = 0.0;
    for (double v : values) sum += (v - result.mean) * (v - result.mean);
    result.std = std::sqrt(sum / static_cast<double>(values.size() - 1));
  }
  return result;
}

}  // namespace teleop::sim
