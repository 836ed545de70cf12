#include <teleop/sim/delay_line.hpp>

#include <cmath>

namespace teleop::sim {

core::ProblemList LinkParams::Validate() const {
  core::ProblemList p;
  p.Require(std::isfinite(delay) && delay >= 0.0 && delay <= 10.0, "delay",
            "a one-way delay in [0, 10] s", delay);
  p.Require(std::isfinite(jitter) && jitter >= 0.0, "jitter", "a jitter >= 0 s", jitter);
  p.Require(std::isfinite(loss) && loss >= 0.0 && loss < 1.0, "loss", "a probability in [0, 1)",
            loss);
  p.Require(std::isfinite(burst_probability) && burst_probability >= 0.0 && burst_probability < 1.0,
            "burst_probability", "a probability per packet in [0, 1)", burst_probability);
  p.Require(std::isfinite(burst_length) && burst_length > 0.0, "burst_length",
            "a mean burst length > 0 s", burst_length);
  p.Require(std::isfinite(period) && period > 0.0, "period", "a period > 0 s", period);
  return p;
}

}  // namespace teleop::sim
