// The composed granular contact law. A contact is evaluated by slots in a fixed order
// (as in LAMMPS GRANULAR): normal -> damping -> cohesion -> tangential -> rolling.
// Each slot is a small struct with a static `eval`, chosen once per run (ContactLawConfig); the
// force loops are instantiated for the chosen combination, so there is no per-contact dispatch.
// Each slot declares how many history doubles it needs; a cohesion slot may act beyond touching
// (`beyond_contact`), up to a range per material pair (PairCoeffs::range_m), which then widens the
// neighbour cut-off and the wall query. Walls use the very same kernel: the wall is a partner of
// infinite radius and mass. A slot's name (the case-file word) is written in its struct only:
// slot_choice_names() and set_slot_by_name() read it from there.
#pragma once
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>
#include <string>
#include <vector>

#include "contact_params.h"
#include "vec3.h"

namespace tiledem {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Resolved parameters of one material pair (SI units).
struct PairCoeffs {
  double kn = 0;             // normal stiffness, N/m (linear law; hysteretic: the loading stiffness k1)
  double kt_over_kn = 0;     // k_t / k_n (Hertz: k_t / S_n, the tangent normal stiffness)
  double zeta = 0;           // normal damping ratio, fraction of critical (from e), or
  double eta_n = -1;         // explicit viscous damping coefficient, N s/m (>= 0 overrides zeta)
  double mu = 0;             // sliding friction coefficient
  double mu_r = 0;           // rolling resistance coefficient
  double zeta_r = 0;         // EPSD viscous rolling damping, fraction of critical
  double kc = 0;             // SJKR cohesion energy density, J/m^3
  double bridge_volume = 0;  // capillary: liquid bridge volume V, m^3
  double surface_tension = 0;  // capillary: surface tension gamma, N/m
  double cos_contact_angle = 1;  // capillary: cos(theta) of the contact angle theta
  double range_m = 0;        // capillary: rupture distance S_c (Lian et al. 1993), m; 0 for other laws
  double e_star = 0;         // Hertz effective modulus E*, Pa
  bool limit_damping = false;  // normal force (elastic + viscous) clamped at >= 0 (LAMMPS limit_damping)
  // Damping corrected for the time step (linear law, damping from restitution): the damping ratio
  // that makes the engine's discrete collision return the target restitution, as a function of the
  // contact's y = omega dt = dt sqrt(k / m_eff) (ContactModel::set_time_step fills it). A polynomial
  // in y / zeta_ymax, least-squares fitted to the discrete collision's zeta at up to 33 points of
  // [0, zeta_ymax]: as close to those points as a linear interpolation between them (zeta(y) is
  // rough at the 0.1-1 % level: the number of steps in contact is an integer), and a few
  // multiply-adds per contact instead of a division, two conversions and a table read.
  static constexpr int kZetaPoly = 5;  // coefficients (degree 4)
  double restitution = -1;   // target coefficient of restitution e (-1: damping not given by e)
  double zeta_ymax = 0;      // omega dt at the end of the fit's range (0: no correction, zeta as it is)
  double zeta_inv_ymax = 0;  // 1 / zeta_ymax
  double zeta_poly[kZetaPoly] = {};  // zeta = sum_i zeta_poly[i] t^i, t = min(omega dt / zeta_ymax, 1)
  // Hysteretic law: unloading/reloading stiffness k2 over the loading stiffness k1 = kn (>= 1). Last,
  // so that the other laws' kernels read the fields at the offsets they had before it.
  double k2_over_k1 = 1;
  // Damping from restitution e in (0, 1]: zeta of the continuous law, and e kept for the correction.
  void set_restitution(double e);
  double zeta_at(double omega_dt) const {
    const double t = std::min(omega_dt * zeta_inv_ymax, 1.0);
    double z = zeta_poly[kZetaPoly - 1];
    for (int i = kZetaPoly - 2; i >= 0; --i) z = z * t + zeta_poly[i];
    return z;
  }
};

// Inputs of one contact, world frame. Partner j may be a wall (r_j = infinity, inv_m_j = 0).
struct ContactInput {
  Vec3 n;            // unit normal, from partner j to granule i
  double overlap;    // delta = r_i + r_j - distance (> 0 when touching), m
  double r_i, r_j;   // radii, m (wall: infinity)
  double r_eff;      // effective radius r_i r_j / (r_i + r_j) (wall: r_i), m
  double m_eff;      // effective mass, kg
  double inv_m_eff;  // 1 / m_eff, 1/kg
  double i_roll;     // effective rolling inertia (Ai et al. 2011, eq. 14), kg m^2
  Vec3 vrel;         // velocity of i's surface relative to j's surface at the contact point, m/s
  Vec3 wrel;         // angular velocity of i relative to j, rad/s
  double dt;         // time step, s
};

// Result: force on i (j gets -force), torques about each centre, N and N m. For a wall partner
// torque_j is the rolling torque on the wall only (its lever-arm torque depends on the wall origin).
struct ContactOutput {
  Vec3 force;
  Vec3 torque_i, torque_j;
  bool open;  // set only by a kernel whose normal slot can open (ContactKernel::can_open): overlapping
              // but carrying no contact force, not counted as a contact
};

// Remove the component of a history vector along the unit normal n and restore its length: the
// spring follows the rotation of the contact plane (LAMMPS granular_model, Luding 2008). The length
// factor 1/sqrt(1 - x), x = (v.n)^2 / |v|^2, uses its series 1 + x/2 + 3x^2/8 below x = 1e-5 (the
// next term, 5/16 x^3, is under 1e-15: exact to double precision), which is the usual case since the
// normal turns by only ~omega dt per step; this keeps a square root off the hot path.
inline void rotate_into_plane(Vec3& v, const Vec3& n) {
  double q = dot(v, n);
  if (q == 0.0) return;
  double v2 = norm2(v);
  // A vector so short that its square underflows (|v| < 1e-154: a rolling spring capped at a contact's
  // vanishing normal force) has no direction to keep: x would be 0/0 and the granule NaN (found in a
  // shear cell with frictionless granules and walls). Such a spring is forgotten.
  if (v2 == 0.0) {
    v = Vec3{};
    return;
  }
  v -= q * n;
  double x = q * q / v2;
  v *= x < 1e-5 ? 1.0 + x * (0.5 + 0.375 * x) : 1.0 / std::sqrt(std::max(1.0 - x, 1e-300));
}

// ---- Slots ---------------------------------------------------------------------------------------
// Each normal slot gives the elastic force `fel`, the stiffness `k` the tangential and rolling slots
// scale with, and the stiffness `kd` the damping slot uses (for the linear law all are k_n). A slot
// with `history` doubles gets them at `h` (first in the contact's history). `can_open`: the elastic
// force can fall to zero while the granules still overlap (a plastic overlap), and the contact is
// then open: no force at all but cohesion, the tangential and rolling springs forgotten (the kernel).
struct NormalLinear {
  static constexpr const char* name = "linear";
  static constexpr int history = 0;
  static constexpr bool can_open = false;
  // Hooke: F = k_n delta.
  static inline void eval(const PairCoeffs& c, const ContactInput& in, double*, double& fel, double& k, double& kd) {
    k = kd = c.kn;
    fel = c.kn * in.overlap;
  }
};
struct NormalHertz {
  static constexpr const char* name = "hertz";
  static constexpr int history = 0;
  static constexpr bool can_open = false;
  // Hertz: F = 4/3 E* sqrt(R) delta^(3/2); tangent stiffness S_n = 2 E* sqrt(R delta)
  // (Johnson, Contact Mechanics, 1985, eq. 4.23; LIGGGHTS model hertz).
  static inline void eval(const PairCoeffs& c, const ContactInput& in, double*, double& fel, double& k, double& kd) {
    double a = std::sqrt(in.r_eff * in.overlap);  // contact radius, m
    k = kd = 2.0 * c.e_star * a;
    fel = (2.0 / 3.0) * k * in.overlap;
  }
};
// Elasto-plastic hysteretic spring (Walton & Braun 1986, J. Rheol. 30, 949; Luding 2008, Granular
// Matter 10, 235, its normal force with no adhesion, k_c = 0, and a constant k2): loading (delta at
// its largest so far, delta_max) along k1 delta, unloading and reloading below delta_max along
// k2 (delta - delta_0), delta_0 = (1 - k1/k2) delta_max the plastic overlap, never below zero:
//   F = k1 delta                             delta >= delta_max  (delta_max = delta)
//   F = max(0, k2 (delta - delta_0))         delta <  delta_max
// k1 = k_n, k2 = k2_over_k1 k1 >= k1. A head-on collision returns e = sqrt(k1 / k2) without viscous
// damping (Luding 2008). The dashpot uses the branch's stiffness (k1 loading, k2 unloading), so
// that each branch is damped at the damping ratio zeta (from `restitution`) and a collision returns
// e sqrt(k1 / k2) (both branches half-cycles of damped oscillators, tests/engine/test_hysteretic.cpp);
// the tangential and rolling springs scale with k1. History: delta_max (1 double, m), read as
// |h[0]| (the neighbour list negates a pair's history when the pair flips).
struct NormalHysteretic {
  static constexpr const char* name = "hysteretic";
  static constexpr int history = 1;
  static constexpr bool can_open = true;
  static inline void eval(const PairCoeffs& c, const ContactInput& in, double* h, double& fel, double& k, double& kd) {
    const double k1 = c.kn, dmax = std::fabs(h[0]);
    k = k1;
    if (in.overlap >= dmax) {  // loading: a new largest overlap
      h[0] = in.overlap;
      fel = k1 * in.overlap;
      kd = k1;
    } else {  // k2 (delta - delta_0) = k2 (delta - delta_max) + k1 delta_max
      const double k2 = c.k2_over_k1 * k1;
      fel = std::max(0.0, k2 * (in.overlap - dmax) + k1 * dmax);
      kd = k2;
    }
  }
};

// Viscous normal damping, F_d = -eta v_n. From restitution e: zeta = -ln e / sqrt(pi^2 + ln^2 e),
// eta = 2 zeta sqrt(m_eff k) for the linear spring (exact restitution of the continuous linear
// spring-dashpot); for Hertz eta = 2 sqrt(5/6) zeta sqrt(m_eff S_n) (Tsuji et al. 1992 as written in
// LIGGGHTS). Velocity Verlet with the damping on the half-step velocity does not return e exactly at
// a finite time step (e.g. 0.49 instead of 0.5 at dt = t_c / 10, 0.068 instead of 0.1, on average
// over where in a step the contact starts); for the linear law the pair's zeta polynomial corrects zeta
// for the contact's omega dt (ContactModel::set_time_step). Hertz is not corrected: its omega changes
// during the contact; nor is the hysteretic law (k is the branch's stiffness, NormalHysteretic).
template <class Normal>
struct DampingViscous {
  static inline double eval(const PairCoeffs& c, const ContactInput& in, double k, double vn) {
    double eta = c.eta_n;
    if (eta < 0) {
      constexpr bool hertz = std::is_same<Normal, NormalHertz>::value;
      constexpr double f = hertz ? 1.8257418583505538 : 2.0;  // 2 sqrt(5/6)
      if constexpr (std::is_same<Normal, NormalLinear>::value) {
        if (c.zeta_ymax > 0) {
          // omega = sqrt(k / m_eff), and sqrt(m_eff k) = m_eff omega: one root, no division
          const double w = std::sqrt(k * in.inv_m_eff);
          return -(2.0 * c.zeta_at(w * in.dt) * in.m_eff * w) * vn;
        }
      }
      eta = f * c.zeta * std::sqrt(in.m_eff * k);
    }
    return -eta * vn;
  }
};

// Cohesion slots return the (signed, negative = attractive) normal force on i; `h` points to their
// history doubles.
struct CohesionNone {
  static constexpr const char* name = "none";
  static constexpr int history = 0;
  static constexpr bool beyond_contact = false;
  static inline double eval(const PairCoeffs&, const ContactInput&, double*) { return 0.0; }
};
// Simplified JKR (LIGGGHTS cohesion sjkr): attractive F = -k_c A, A the area of the overlap lens
// (sphere-sphere: exact lens circle; sphere-plane: pi (2 r delta - delta^2)). Acts only in contact.
struct CohesionSJKR {
  static constexpr const char* name = "sjkr";
  static constexpr int history = 0;
  static constexpr bool beyond_contact = false;
  static inline double eval(const PairCoeffs& c, const ContactInput& in, double*) {
    double a2;
    if (std::isinf(in.r_j)) {
      a2 = in.overlap * (2.0 * in.r_i - in.overlap);
    } else {
      double d = in.r_i + in.r_j - in.overlap;
      a2 = -(d - in.r_i - in.r_j) * (d + in.r_i - in.r_j) * (d - in.r_i + in.r_j) * (d + in.r_i + in.r_j) /
           (4.0 * d * d);
    }
    return -c.kc * M_PI * (a2 > 0 ? a2 : 0.0);
  }
};
// Pendular liquid bridge (capillary cohesion): attractive force of Willett et al. 2000 (Langmuir 16,
// 9396; their simplified closed form, for small contact angles),
//   F = 2 pi R gamma cos(theta) / (1 + 2.1 S+ + 10 S+^2),  S+ = (S / 2) sqrt(R / V),
// with S the surface gap (0 in contact), V the bridge volume and R the Derjaguin radius
// 2 R1 R2 / (R1 + R2) for unequal spheres (Willett et al. 2000; R for equal spheres, 2 R for a sphere
// on a plane: the sphere-plane limit). The bridge forms when the surfaces touch and ruptures at
// S_c = (1 + theta / 2) V^(1/3) (Lian et al. 1993, J. Colloid Interface Sci. 161, 138); it never forms
// across a gap. History: 1 double, nonzero while the bridge exists (its sign may flip with the pair).
struct CohesionCapillary {
  static constexpr const char* name = "capillary";
  static constexpr int history = 1;
  static constexpr bool beyond_contact = true;
  static inline double eval(const PairCoeffs& c, const ContactInput& in, double* h) {
    double s = 0;  // surface gap, m
    if (in.overlap > 0) {
      h[0] = 1.0;
    } else {
      s = -in.overlap;
      if (h[0] == 0.0 || s >= c.range_m) {
        h[0] = 0.0;
        return 0.0;
      }
    }
    double R = 2.0 * in.r_eff;  // Derjaguin radius (r_eff = R1 R2 / (R1 + R2); wall: r_eff = R1)
    double sp = 0.5 * s * std::sqrt(R / c.bridge_volume);
    return -2.0 * M_PI * R * c.surface_tension * c.cos_contact_angle / (1.0 + sp * (2.1 + 10.0 * sp));
  }
};

struct TangentialNone {
  static constexpr const char* name = "none";
  static constexpr int history = 0;
  static inline Vec3 eval(const PairCoeffs&, const ContactInput&, double, double, double*) { return {}; }
};
// Linear tangential spring with Coulomb cap (Cundall & Strack 1979; LAMMPS hooke/history).
// History xi (3 doubles): the spring elongation, rotated into the current tangent plane each step
// keeping its length; on sliding it is reset to the length that gives the Coulomb force.
struct TangentialSpringCoulomb {
  static constexpr const char* name = "spring_coulomb";
  static constexpr int history = 3;
  static inline Vec3 eval(const PairCoeffs& c, const ContactInput& in, double k, double fn_abs, double* h) {
    Vec3 xi{h[0], h[1], h[2]};
    // Rotate the spring into the tangent plane, keeping its length
    rotate_into_plane(xi, in.n);
    // Advance with the tangential sliding velocity
    Vec3 vt = in.vrel - dot(in.vrel, in.n) * in.n;
    xi += vt * in.dt;
    double kt = c.kt_over_kn * k;
    Vec3 ft = -kt * xi;
    // Coulomb cap: slide, and keep the spring at the sliding force
    double ft2 = norm2(ft), fmax = c.mu * fn_abs;
    if (ft2 > fmax * fmax) {
      double s = fmax / std::sqrt(ft2);
      ft *= s;
      xi *= s;
    }
    h[0] = xi.x; h[1] = xi.y; h[2] = xi.z;
    return ft;
  }
};

struct RollingNone {
  static constexpr const char* name = "none";
  static constexpr int history = 0;
  static inline Vec3 eval(const PairCoeffs&, const ContactInput&, double, double, double*) { return {}; }
};
// Elastic-plastic spring-dashpot rolling resistance, Ai et al., Powder Technol. 206 (2011) 269, model
// type C (EPSD): spring torque M_k -= k_r dtheta_r with k_r = 2.25 k_n mu_r^2 R^2 (eq. 13), capped at
// M_max = mu_r R |F_n| (eq. 10); viscous part -C_r w_r with C_r = 2 zeta_r sqrt(I_r k_r) (eq. 15)
// only while the spring is below the cap (f = 0 in eq. 16). History: M_k (3 doubles), in the tangent
// plane. Returns the torque on i (j gets the opposite).
struct RollingEPSD {
  static constexpr const char* name = "epsd";
  static constexpr int history = 3;
  static inline Vec3 eval(const PairCoeffs& c, const ContactInput& in, double k, double fn_el, double* h) {
    Vec3 m{h[0], h[1], h[2]};
    rotate_into_plane(m, in.n);
    Vec3 wr = in.wrel - dot(in.wrel, in.n) * in.n;  // rolling part (twisting excluded)
    double kr = 2.25 * k * c.mu_r * c.mu_r * in.r_eff * in.r_eff;
    m -= kr * in.dt * wr;
    double mmax = c.mu_r * in.r_eff * std::fabs(fn_el);
    double mk2 = norm2(m);
    Vec3 out;
    if (mk2 > mmax * mmax) {
      m *= mmax / std::sqrt(mk2);
      out = m;
    } else {
      out = m - (2.0 * c.zeta_r * std::sqrt(in.i_roll * kr)) * wr;
    }
    h[0] = m.x; h[1] = m.y; h[2] = m.z;
    return out;
  }
};
// Constant directional torque (CDT, Ai et al. 2011 model type A): M = -mu_r R |F_n| w_r / |w_r|.
// No history; chatters at rest, which is why EPSD is the default.
struct RollingCDT {
  static constexpr const char* name = "cdt";
  static constexpr int history = 0;
  static inline Vec3 eval(const PairCoeffs& c, const ContactInput& in, double, double fn_el, double*) {
    Vec3 wr = in.wrel - dot(in.wrel, in.n) * in.n;
    double w = norm(wr);
    if (w < 1e-12) return {};
    return wr * (-c.mu_r * in.r_eff * std::fabs(fn_el) / w);
  }
};

// ---- Composition ---------------------------------------------------------------------------------
template <class Normal, class Tangential, class Rolling, class Cohesion>
struct ContactKernel {
  static constexpr int history = Normal::history + Tangential::history + Rolling::history + Cohesion::history;
  // Pairs with a gap below PairCoeffs::range_m are evaluated too (else only touching ones)
  static constexpr bool beyond_contact = Cohesion::beyond_contact;
  static constexpr bool needs_roll_inertia = std::is_same<Rolling, RollingEPSD>::value;
  static constexpr bool can_open = Normal::can_open;  // ContactOutput::open is set
  // Evaluate one contact: touching (in.overlap > 0), or, for a law that acts beyond contact, a gap
  // below the pair's range. `h` points to history doubles: normal, tangential, rolling, cohesion.
  static inline void eval(const PairCoeffs& c, const ContactInput& in, double* h, ContactOutput& out) {
    constexpr int hn = Normal::history;                               // the normal slot's history
    constexpr int hc = Normal::history + Tangential::history + Rolling::history;  // the cohesion slot's
    if constexpr (beyond_contact) {
      if (!(in.overlap > 0)) {
        // Apart: only cohesion acts; the springs of the contact that ended are forgotten
        for (int q = 0; q < hc; ++q) h[q] = 0.0;
        out.force = Cohesion::eval(c, in, h + hc) * in.n;
        out.torque_i = out.torque_j = Vec3{};
        if constexpr (Normal::can_open) out.open = false;
        return;
      }
    }
    // Normal and damping
    double fel, k, kd;
    Normal::eval(c, in, h, fel, k, kd);
    if constexpr (Normal::can_open) {
      if (!(fel > 0)) {
        // Open (overlap below the plastic overlap): only cohesion acts; the tangential and rolling
        // springs are forgotten, the normal slot's history (the plastic deformation) is kept
        for (int q = hn; q < hc; ++q) h[q] = 0.0;
        out.force = Cohesion::eval(c, in, h + hc) * in.n;
        out.torque_i = out.torque_j = Vec3{};
        out.open = true;
        return;
      }
      out.open = false;
    }
    double vn = dot(in.vrel, in.n);
    double fn = fel + DampingViscous<Normal>::eval(c, in, kd, vn);
    // Without the limit the dashpot pulls near the end of a damped contact (fn < 0), as LAMMPS does
    // unless `limit_damping` is set
    if (c.limit_damping && fn < 0) fn = 0;
    double fc = Cohesion::eval(c, in, h + hc);
    // Tangential (Coulomb limit on the repulsive normal force incl. damping, as LAMMPS)
    Vec3 ft = Tangential::eval(c, in, k, std::fabs(fn), h + hn);
    // Rolling (limit on the elastic normal force)
    Vec3 mr = Rolling::eval(c, in, k, fel, h + hn + Tangential::history);
    // Assemble: force on i; torques from the tangential force at the contact point and rolling
    Vec3 nxft = cross(in.n, ft);
    out.force = (fn + fc) * in.n + ft;
    out.torque_i = -in.r_i * nxft + mr;
    out.torque_j = std::isinf(in.r_j) ? -mr : -in.r_j * nxft - mr;  // wall: rolling torque only
  }
};

// Call f(ContactKernel<...>{}) for the law chosen at run time.
template <class F>
void dispatch_contact_law(const ContactLawConfig& law, F&& f);

// Material-pair coefficient table and the law; validates combinations at start-up.
class ContactModel {
 public:
  ContactModel() = default;
  // Build from materials, pairs (by material name) and the law. Throws ConfigError, naming `where`
  // (the case file) and the pair, for a bad combination, an unknown material or a bad value.
  ContactModel(const std::vector<MaterialConfig>& materials, const std::vector<PairConfig>& pairs,
               const ContactLawConfig& law, const std::string& where);
  const ContactLawConfig& law() const { return law_; }
  int history_size() const { return history_; }
  // How far beyond touching the law acts: the largest PairCoeffs::range_m of the defined pairs for a
  // slot that acts beyond contact, else 0. m.
  double range() const;
  int material_count() const { return nmat_; }
  int material_index(const std::string& name) const;  // -1 if unknown
  const std::string& material_name(int i) const { return names_[i]; }
  double density(int m) const { return density_[m]; }
  const PairCoeffs& coeffs(int mi, int mj) const { return table_[mi * nmat_ + mj]; }
  bool has_pair(int mi, int mj) const { return defined_[mi * nmat_ + mj]; }
  // Largest stiffness of any defined pair involving material m (N/m; Hertz: at `impact_speed`;
  // hysteretic: the unloading stiffness k2, the stiffer branch).
  double max_stiffness(int m, double r_min, double m_min, double impact_speed) const;
  // Duration of a head-on collision of the pair (mi, mj) for effective mass m_eff (kg) and radius
  // r_eff (m), s. Linear: the overlap of the damped spring returns to zero after t_c = pi / omega_d,
  // omega_d = sqrt(k / m_eff - (eta / 2 m_eff)^2) (e.g. Schaefer et al. 1996), eta the pair's viscous
  // coefficient (from e: 2 zeta sqrt(m_eff k)); infinite when overdamped (no rebound). Hertz: the
  // undamped t_c = 2.94 delta_max / v at impact speed v (m/s), delta_max = (15 m_eff v^2 / (16 E*
  // sqrt(r_eff)))^(2/5) (Johnson 1985, eq. 11.24). With limit_damping a damped linear contact ends
  // earlier, when the clamped force reaches zero. Hysteretic: until the force returns to zero at the
  // plastic overlap: loading on k1 until the approach stops, t_1 = acos(zeta_1) / omega_d1, then
  // unloading from rest on k2 until the spring is relaxed, t_2 = (pi - acos(zeta_2)) / omega_d2
  // (zeta_b, omega_b of branch b; undamped pi / (2 omega_1) + pi / (2 omega_2)); infinite when the
  // unloading branch is overdamped.
  double contact_duration(int mi, int mj, double m_eff, double r_eff, double impact_speed) const;

  // Direct construction for tests: one material, one pair.
  static ContactModel single(const ContactLawConfig& law, const PairCoeffs& c, double density);
  // Set the pair of materials (a, b) directly (tests, bench).
  void set_pair(int a, int b, const PairCoeffs& c);
  int add_material(const std::string& name, double density);

  static PairCoeffs resolve(const PairConfig& p, const MaterialConfig& a, const MaterialConfig& b,
                            const std::string& where);
  static void validate(const ContactLawConfig& law);
  static double restitution_to_zeta(double e);
  // The engine's own discrete normal collision of the linear spring-dashpot (half kick, drift, force
  // with the half-step velocity, half kick; the force acts while the overlap is > 0), averaged over
  // 64 evenly spread positions of the first contact within a time step: the effective restitution
  // for damping ratio zeta at omega dt = dt sqrt(k / m_eff) (dimensionless), and its inverse (the
  // zeta that gives e, by bisection).
  static double discrete_restitution(double zeta, double omega_dt);
  static double discrete_zeta(double e, double omega_dt);
  // Fit the zeta polynomials of the pairs whose damping comes from restitution (linear law) for time step
  // dt (s); m_eff_min (kg) is the lightest contact's effective mass (the largest omega dt). Called by
  // Engine::set_time_step. No-op for Hertz or m_eff_min <= 0.
  void set_time_step(double dt, double m_eff_min);

 private:
  ContactLawConfig law_;
  int history_ = 0;
  int nmat_ = 0;
  std::vector<std::string> names_;
  std::vector<double> density_;
  std::vector<PairCoeffs> table_;
  std::vector<char> defined_;
};

template <class F>
void dispatch_contact_law(const ContactLawConfig& law, F&& f) {
  auto with_cohesion = [&](auto n, auto t, auto r) {
    using N = decltype(n); using T = decltype(t); using R = decltype(r);
    switch (law.cohesion) {
      case CohesionLaw::none: f(ContactKernel<N, T, R, CohesionNone>{}); break;
      case CohesionLaw::sjkr: f(ContactKernel<N, T, R, CohesionSJKR>{}); break;
      case CohesionLaw::capillary: f(ContactKernel<N, T, R, CohesionCapillary>{}); break;
    }
  };
  auto with_rolling = [&](auto n, auto t) {
    switch (law.rolling) {
      case RollingLaw::none: with_cohesion(n, t, RollingNone{}); break;
      case RollingLaw::epsd: with_cohesion(n, t, RollingEPSD{}); break;
      case RollingLaw::cdt: with_cohesion(n, t, RollingCDT{}); break;
    }
  };
  auto with_tangential = [&](auto n) {
    if (law.tangential == TangentialLaw::spring_coulomb) with_rolling(n, TangentialSpringCoulomb{});
    else with_rolling(n, TangentialNone{});
  };
  switch (law.normal) {
    case NormalLaw::linear: with_tangential(NormalLinear{}); break;
    case NormalLaw::hertz: with_tangential(NormalHertz{}); break;
    case NormalLaw::hysteretic: with_tangential(NormalHysteretic{}); break;
  }
}

}  // namespace tiledem
