// Rolling resistance: the elastic-plastic spring-dashpot (EPSD) rolling model of Ai, Chen,
// Rotter & Ooi (2011, Powder Technology 206:269, their "model type C", without its optional
// dashpot). Round discs roll too easily: a 2D assembly of discs has far less shear strength than
// angular ballast unless rolling is resisted at the contacts.
//
//   M_r <- M_r - k_r dtheta_r,   |M_r| <= M_max = mu_r R* F_n,   dtheta_r = (omega_B - omega_A) dt
//   k_r = c_r k_n mu_r^2 R*^2   (c_r = 2.25, Ai et al.'s prefactor; `rolling_stiffness`)
//
// R* = R_A R_B / (R_A + R_B) for two discs, the disc's radius against a wall. The moment acts
// as +M_r on the second body and -M_r on the first; it does no work on the centres. Stored
// energy M_r^2 / (2 k_r); what the cap removes is rolling dissipation, booked (trapezoidal, as
// the shear slip of contact_linear.hpp) so that the energy ledger closes. The rolling slot of
// contact_model.hpp (registered in contact_law.hpp): disc-disc and disc-wall contacts share it,
// branch-free for the vectorized pair loop; k_r enters the rotational stable step.
//
// Mixing: mu_r of two materials is the smaller; c_r their mean; a wall takes its own mu_r
// (`rolling_friction` on [[wall]]) or the disc's, and the disc's c_r. Off unless some contact
// has mu_r > 0 (the kernels without it are used).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "dem/contact_model.hpp"

namespace ts::dem {

struct RollingLaw {
  struct MaterialPart {
    double rolling_friction = 0.0;   // mu_r; 0 = no rolling resistance
    double rolling_stiffness = 2.25;  // c_r in k_r = c_r k_n mu_r^2 R*^2 (Ai et al. 2011)
  };
  struct WallPart {
    double rolling_friction = -1.0;  // < 0: take the disc material's
  };
  struct Params {
    double mu_r = 0.0, c_r = 0.0;
  };
  static constexpr std::array<Coefficient<MaterialPart, WallPart, Params>, 2> coefficients{{
      {.key = "rolling_friction", .material = &MaterialPart::rolling_friction, .wall = &WallPart::rolling_friction,
       .param = &Params::mu_r, .pair_mix = PairMix::Min, .wall_mix = WallMix::OwnOrDisc,
       .range = Range::NonNegative, .range_message = "must be >= 0 (mu_r; 0 = no rolling resistance)"},
      {.key = "rolling_stiffness", .material = &MaterialPart::rolling_stiffness, .wall = nullptr,
       .param = &Params::c_r, .pair_mix = PairMix::Mean, .wall_mix = WallMix::Disc, .range = Range::Positive,
       .range_message = "must be > 0 (c_r in k_r = c_r kn mu_r^2 R*^2)", .fallback = 2.25},
  }};
  static constexpr int kHistory = 1;  // M_r

  static bool active(const Params& p) { return p.mu_r > 0.0; }

  // k_r = c_r k_n mu_r^2 R*^2; 0 when mu_r = 0 (no rolling resistance).
  static inline double stiffness(double prefactor, double kn, double mu_r, double r_eff) {
    return prefactor * kn * mu_r * mu_r * r_eff * r_eff;
  }
  // Updates the stored rolling moment `mr` for the relative spin `dspin` (omega_B - omega_A)
  // over `dt` with normal force `fn` (>= 0; 0 = no contact: the moment is released) and
  // returns the dissipated work of the step.
  static inline double apply(double kr, double mu_r, double r_eff, bool active, double fn, double dspin, double dt,
                             double& mr) {
    const double dtheta = dspin * dt;
    const double old = mr;
    const double trial = old - kr * dtheta;
    const double cap = mu_r * r_eff * fn;
    const double capped = std::clamp(trial, -cap, cap);
    const double out = active ? capped : 0.0;
    mr = out;
    const double inv_2kr = kr > 0.0 ? 0.5 / kr : 0.0;
    return -0.5 * (old + out) * dtheta - (out * out - old * old) * inv_2kr;
  }
  static inline double stored(double kr, double mr) { return kr > 0.0 ? mr * mr / (2.0 * kr) : 0.0; }

  // The sub-model interface of contact_model.hpp.
  static inline void moment(const Params& p, const ContactKinematics& c, double fn, double kn, double* h,
                            double& m, double& work) {
    double mr = h[0];
    work = apply(stiffness(p.c_r, kn, p.mu_r, c.reff), p.mu_r, c.reff, c.active, fn, c.spin, c.dt, mr);
    h[0] = mr;
    m = mr;
  }
  static double energy(const Params& p, double kn, double reff, const double* h) {
    return stored(stiffness(p.c_r, kn, p.mu_r, reff), h[0]);
  }
  static void add_step(const Params& p, double kn, double reff, StepStiffness& s) {
    s.rotational += stiffness(p.c_r, kn, p.mu_r, reff);
  }
};

}  // namespace ts::dem
