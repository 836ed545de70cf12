#pragma once
// Virtual fixtures acting on the proxy (section IV) and the virtual coupling (section III).
//
// Sign convention (docs/model.md): every force is named by the body it acts on.
//   force on the master  f_cm = K_r (x_p - x_m)                      (eq. 9)
//   force on the proxy   f_r  = K_r (x_m - x_p) - b xdot_p = -f_cm - b xdot_p   (eq. 8)
// The proxy is a first-order admittance, xdot_p = k_S * (forces on the proxy) (eq. 12, 15, 20),
// so eq. 7 is read as a velocity law (docs/model.md says why). Each proxy update below integrates
// its law exactly over one period with the master held still, so it is unconditionally stable.

#include <teleop/core/guidance_field.hpp>

#include <string_view>

namespace teleop::core {

enum class FixtureKind {
  kFreehand,      ///< No guidance: the proxy follows the master through the coupling.
  kDirectActive,  ///< Eq. 13: a force straight onto the master, no proxy.
  kActive,        ///< Eq. 14-15: pushes the proxy along the velocity field.
  kPassive,       ///< Eq. 16-22: anisotropic admittance with one-way attenuation.
};

/// "freehand", "direct_active", "active", "passive".
std::string_view ToString(FixtureKind kind);
/// Parses the names above; false when `name` is none of them.
bool ParseFixtureKind(std::string_view name, FixtureKind& kind);

struct FixtureSelection {
  FixtureKind kind = FixtureKind::kPassive;
  bool speed_guidance = true;
  bool operator==(const FixtureSelection& o) const {
    return kind == o.kind && speed_guidance == o.speed_guidance;
  }
  bool operator!=(const FixtureSelection& o) const { return !(*this == o); }
};

/// The virtual coupling between master and proxy (eq. 8-9).
struct CouplingParams {
  double stiffness = 0.2;  ///< K_r, N/m (table I: k_r).
  double damping = 0.35;   ///< b, N s/m, between the proxy and the environment (table I).
  ProblemList Validate() const;
};

/// Admittance gain k_S of the proxy and its speed controller (eq. 22).
struct AdmittanceParams {
  double velocity_scale = 1.0;  ///< k_sv, m/(N s) (table I).
  double k_p = 5.0;             ///< k_p of eq. 22, s/m (table I); key `k_p` (was `speed_gain`).
  /// Bounds of exp(k_p v_e) in eq. 22 so that no input makes k_S overflow or vanish.
  double min_speed_factor = 1e-3;
  double max_speed_factor = 1e3;
  /// Cut-off of the first-order filter estimating the proxy speed v_p for eq. 22, Hz. 0: no filter.
  double speed_filter_cutoff = 0.0;
  ProblemList Validate() const;
};

/// Active fixture (eq. 13-15).
struct ActiveParams {
  /// k_pf of eq. 13-14, N s/m: force per m/s of velocity error.
  double velocity_gain = 1.0;
  /// Force of the active fixture without speed guidance, f_dir = k_pf delta_d (section IV.A), N.
  /// The paper reuses the symbol k_pf; here it is its own parameter because its unit differs.
  double direction_force = 0.1;
  ProblemList Validate() const;
};

/// Passive fixture (eq. 16-21).
struct PassiveParams {
  double preferred_gain = 1.0;  ///< k_delta, dimensionless, along delta_d (eq. 18).
  double attenuation = 0.2;     ///< k_tau in (0, 1], across and against delta_d (eq. 19, 21).
  ProblemList Validate() const;
};

/// Speed gain k_S (eq. 22), m/(N s): k_sv exp(k_p (v_d - v_p)) bounded, or k_sv without speed
/// guidance.
double SpeedGain(const AdmittanceParams& params, bool speed_guidance, double desired_speed,
                 double proxy_speed);

/// Per-direction first-order rates of the proxy law, 1/s, and the drift along delta_d.
struct ProxyLaw {
  double rate_along = 0.0;   ///< Rate of the coupling error component along delta_d, 1/s.
  double rate_across = 0.0;  ///< Rate of the components across delta_d, 1/s.
  double drift_along = 0.0;  ///< Velocity along delta_d independent of the error, m/s.
};

/// Proxy law of the freehand proxy: xdot_p = k_sv (K_r e - b xdot_p), e = x_m - x_p.
ProxyLaw FreehandLaw(const CouplingParams& coupling, double velocity_scale);
/// Active fixture, eq. 14-15 with the coupling damping b of eq. 8, solved for xdot_p.
/// With speed guidance f_dir = k_pf (v_d delta_d - (xdot_p . delta_d) delta_d); without it
/// f_dir = direction_force delta_d.
ProxyLaw ActiveLaw(const CouplingParams& coupling, const ActiveParams& active, double k_s,
                   bool speed_guidance, double desired_speed);
/// Passive fixture, eq. 20-21 with b: `forward` when delta_d . f_r >= 0 (eq. 20), else eq. 21.
ProxyLaw PassiveLaw(const CouplingParams& coupling, const PassiveParams& passive, double k_s,
                    bool forward);

/// 1 - exp(-rate dt): the fraction of an error component closed in dt s by de/dt = -rate e.
double ClosedFraction(double rate, double dt);

/// ClosedFraction of the last two (rate in 1/s, dt in s) pairs asked for, bit-identical to it. The
/// freehand and active laws and the passive law without speed guidance (forward and backward)
/// have constant rates: no expm1 per step. Eq. 22's k_S changes the rates every step.
struct ClosedFractionCache {
  double rate[2] = {-1.0, -1.0};  ///< 1/s; < 0: empty slot.
  double dt[2] = {-1.0, -1.0};    ///< s.
  double closed[2] = {0.0, 0.0};
  int next = 0;  ///< Slot to overwrite on a miss.
  double Get(double rate, double dt) noexcept;
};

/// Advances the proxy by `dt` seconds under `law` with the master held at `x_master`: the exact
/// solution of the linear law along `direction` (unit, or zero for an isotropic law using
/// rate_across) and across it. Returns the new proxy position.
Vec3 AdvanceProxy(const ProxyLaw& law, const Vec3& direction, const Vec3& x_master,
                  const Vec3& x_proxy, double dt);
/// The same, with the closed fractions taken from `cache` (identical results).
Vec3 AdvanceProxy(const ProxyLaw& law, const Vec3& direction, const Vec3& x_master,
                  const Vec3& x_proxy, double dt, ClosedFractionCache& cache);

}  // namespace teleop::core
