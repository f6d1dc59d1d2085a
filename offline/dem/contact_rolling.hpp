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
// the shear slip of contact_linear.hpp) so that the energy ledger closes. One sub-model for
// disc-disc and disc-wall contacts, branch-free for the vectorized pair loop.
#pragma once

#include <algorithm>
#include <cmath>

namespace ts::dem {

struct RollingLaw {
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
};

}  // namespace ts::dem
