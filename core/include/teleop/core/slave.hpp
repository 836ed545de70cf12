#pragma once
// The slave tool of section IV.A: a second device holding the tool, joined to the proxy through a
// second virtual spring, with motion scaling, tremor removal, a clutch and safety limits; and a
// simulated slave plant with a stiff wall. Params / State / Step; nothing here allocates.
//
// Forces (docs/slave.md): the second coupling pulls the slave toward its target,
//   f_slave = K_2 (x_target - x_slave) + B_2 (v_target - v_slave),
// and acts on the proxy with the opposite sign, scaled by the force scale:
// f_on_proxy = -force_scale f_slave. In steady contact the force on the master is then
// force_scale times the contact force on the tool (eq. 9 with the proxy at rest). Force scale and
// motion scale S are independent; the loop gain of the bilateral chain is force_scale S
// (docs/slave.md).

#include <teleop/core/types.hpp>

#include <array>

namespace teleop::core {

/// The second virtual coupling between proxy and slave.
struct SlaveCouplingParams {
  double stiffness = 300.0;  ///< K_2, N/m.
  double damping = 5.0;      ///< B_2, N s/m.
  double force_scale = 1.0;  ///< Force on the proxy per unit coupling force on the slave, > 0.
  ProblemList Validate() const;
};

/// Motion scaling about an anchor: x_target = anchor_slave + S (x_p - anchor_proxy), S diagonal.
struct MotionScalingParams {
  Vec3 scale = Vec3::Ones();  ///< Per axis, > 0 (0.2 for microsurgery, 1 for 1:1, > 1 allowed).
  ProblemList Validate() const;
};

/// Tremor removal on the proxy-to-slave path: a Butterworth low-pass (order 2 or 4) followed by an
/// optional notch, designed by the bilinear transform with pre-warping at `sample_rate`.
struct TremorFilterParams {
  bool enabled = true;
  double sample_rate = 1000.0;    ///< Hz.
  double lowpass_cutoff = 4.0;    ///< Hz.
  int lowpass_order = 2;          ///< 2 or 4.
  double notch_frequency = 10.0;  ///< Hz, centre of physiological tremor (8-12 Hz); 0: no notch.
  double notch_bandwidth = 6.0;   ///< Hz, -3 dB width of the notch.
  ProblemList Validate() const;
};

/// Workspace and safety limits of the slave.
struct SlaveLimitsParams {
  Vec3 box_min = Vec3::Constant(-1.0);  ///< m.
  Vec3 box_max = Vec3::Constant(1.0);   ///< m.
  double max_speed = 0.5;               ///< Of the target, m/s.
  double max_force = 10.0;              ///< Of the coupling force on the slave, N.
  ProblemList Validate() const;
};

struct SlaveChannelParams {
  SlaveCouplingParams coupling;
  MotionScalingParams scaling;
  TremorFilterParams tremor;
  SlaveLimitsParams limits;
  ProblemList Validate() const;
};

/// One second-order section, direct form II transposed, on three axes at once.
struct Biquad {
  double b0 = 1, b1 = 0, b2 = 0, a1 = 0, a2 = 0;
  /// Frequency response at `frequency` Hz for `sample_rate` Hz: magnitude and phase (rad).
  void Response(double frequency, double sample_rate, double& magnitude, double& phase) const;
};

/// The designed cascade (at most three sections).
struct TremorFilterDesign {
  std::array<Biquad, 3> sections;
  int count = 0;
  /// Magnitude (linear) and phase delay (s) of the whole cascade at `frequency` Hz.
  double Magnitude(double frequency) const;
  double Delay(double frequency) const;
  /// The share of an input step that reaches the output in the same sample: the product of the
  /// sections' b0 (1 without sections).
  double DirectGain() const;
  double sample_rate = 1000.0;
};
TremorFilterDesign DesignTremorFilter(const TremorFilterParams& params);

struct TremorFilterState {
  // Eigen leaves a default-constructed vector uninitialised: zero them, so a copy of a fresh
  // state reads defined values (FilterSample sets them on its first call anyway).
  std::array<Vec3, 3> s1{Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
  std::array<Vec3, 3> s2{Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
  bool initialised = false;
};
/// Filters one sample; on the first call the state starts at steady state on `input` (no
/// transient from zero).
Vec3 FilterSample(const TremorFilterDesign& design, TremorFilterState& state,
                  const Vec3& input) noexcept;

/// State of the proxy-to-slave channel, owned by the slave.
struct SlaveChannelState {
  bool anchored = false;
  Vec3 anchor_proxy = Vec3::Zero();  ///< m.
  Vec3 anchor_slave = Vec3::Zero();  ///< m.
  Vec3 scale = Vec3::Ones();         ///< Scale the anchor was taken with.
  bool was_holding = false;          ///< Clutched or proxy lost at the last step.
  TremorFilterState filter;
  Vec3 target = Vec3::Zero();           ///< Last target, m.
  Vec3 target_velocity = Vec3::Zero();  ///< m/s.
  bool target_valid = false;
};

struct SlaveChannelInput {
  Vec3 proxy_position = Vec3::Zero();  ///< m.
  bool proxy_alive = true;             ///< False: the proxy is lost, hold position.
  bool clutch = false;                 ///< Clutch (indexing) button held.
  Vec3 slave_position = Vec3::Zero();  ///< m.
  Vec3 slave_velocity = Vec3::Zero();  ///< m/s.
  double dt = 0.001;                   ///< s.
};

struct SlaveChannelOutput {
  Vec3 target = Vec3::Zero();          ///< Where the slave is pulled, m (inside the box).
  Vec3 coupling_force = Vec3::Zero();  ///< Force of the second spring on the slave, N (limited).
  Vec3 force_on_proxy = Vec3::Zero();  ///< -force_scale coupling_force, N (zero when held).
  bool holding = false;                ///< Clutched or proxy lost: the target is held.
  bool force_limited = false;
  bool position_limited = false;
  bool speed_limited = false;
};

/// The stiffness of the sampled spring at the slave's admittance port (docs/passivity.md, "The
/// sampled spring"), N/m per axis: force_scale S b0 K_2, how much the second spring's force on
/// the proxy changes within the same sample per metre of a step of the position it follows (b0
/// the filter's DirectGain); an upper bound where a limit or the ramp acts. The damper B_2 moves
/// the force by B_2 / dt too, but its share of a step's work telescopes (1/4 B_2 T (v_N^2 - v_0^2)
/// plus 1/4 B_2 T sum |dv|^2, of order B_2 T^2 on the acceleration): it is no negative damping
/// and is not counted (counted, it withheld an unfiltered slave's steps over DDS).
Vec3 ChannelPortStiffness(const SlaveChannelParams& params, const TremorFilterDesign& filter,
                          const Vec3& scale) noexcept;

/// One step of the channel: scale about the anchor (re-taken when the clutch is released, when the
/// proxy comes back, when the scale changes and at the first proxy sample), filter, limit, and the
/// second spring. `scale` may differ from params.scaling.scale (changed at run time).
SlaveChannelOutput StepSlaveChannel(const SlaveChannelParams& params,
                                    const TremorFilterDesign& filter, const Vec3& scale,
                                    SlaveChannelState& state,
                                    const SlaveChannelInput& input) noexcept;

/// A plane wall in the slave's environment: points with normal . (x - point) < 0 are inside.
struct WallParams {
  bool enabled = false;
  Vec3 point = Vec3::Zero();    ///< m.
  Vec3 normal = Vec3::UnitX();  ///< Unit, out of the wall into free space.
  double stiffness = 2000.0;    ///< N/m.
  double damping = 5.0;         ///< N s/m (only while penetrating and moving in).
  ProblemList Validate() const;
};
/// Contact force of the wall on a tool at `position` moving at `velocity`, N (never pulls).
Vec3 WallForce(const WallParams& wall, const Vec3& position, const Vec3& velocity) noexcept;

/// The simulated slave tool: a mass-damper driven by the second coupling and the wall.
struct SlavePlantParams {
  double mass = 0.1;     ///< kg.
  double damping = 1.0;  ///< N s/m.
  int substeps = 10;     ///< Semi-implicit Euler substeps per period (stiff wall).
  ProblemList Validate() const;
};
struct SlavePlantState {
  Vec3 position = Vec3::Zero();       ///< m.
  Vec3 velocity = Vec3::Zero();       ///< m/s.
  Vec3 contact_force = Vec3::Zero();  ///< Last wall force, N.
};
/// Advances the plant by `dt` under the coupling force (held) and the wall (re-evaluated each
/// substep).
void StepSlavePlant(const SlavePlantParams& params, const WallParams& wall, SlavePlantState& state,
                    const Vec3& coupling_force, double dt) noexcept;

}  // namespace teleop::core
