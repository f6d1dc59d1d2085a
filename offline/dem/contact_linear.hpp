// The linear contact law (Cundall & Strack 1979; PFC "linear" model) as three sub-models of
// contact_model.hpp: a Hooke normal spring F_n = k_n overlap (no tension), an incremental shear
// spring F_s <- F_s - k_s dU_s capped by Coulomb friction mu F_n, and normal/shear dashpots
// c = 2 zeta sqrt(m* k) (zeta = critical damping ratio; the shear dashpot is off while sliding,
// as in PFC). The dashpot force is not clipped, so a damped impact has restitution
// e = exp(-pi zeta / sqrt(1 - zeta^2)). Disc-disc and disc-wall contacts share it.
//
// Dissipation is the trapezoidal work over the step's displacement increment, which is exactly
// the work leapfrog puts into kinetic energy (sum_k f^k (u^{k-1/2} + u^{k+1/2}) dt/2
// re-indexed), so the ledger closes to O(dt^2): slip = -(fs_old + fs_new)/2 dU_s - change in
// stored shear energy; dashpot = -(fd_old + fd_new)/2 dU. An inactive contact returns zero force
// and releases its state; the same formulas then book the last step's work.
#pragma once

#include <array>
#include <cmath>

#include "dem/contact_model.hpp"

namespace ts::dem {

// Normal: F_n = k_n overlap; stored energy k_n overlap^2 / 2.
struct HookeNormal {
  struct MaterialPart {
    double kn = 1e8;  // N/m
  };
  struct WallPart {
    double kn = 1e8;  // N/m
  };
  struct Params {
    double kn = 0.0;
  };
  static constexpr std::array<Coefficient<MaterialPart, WallPart, Params>, 1> coefficients{{
      {.key = "kn", .material = &MaterialPart::kn, .wall = &WallPart::kn, .param = &Params::kn,
       .pair_mix = PairMix::Stiffness, .wall_mix = WallMix::Stiffness, .range = Range::Positive,
       .range_message = "must be > 0 (N/m)", .required = true},
  }};
  static constexpr int kHistory = 0;

  static inline double stiffness(const Params& p) { return p.kn; }
  static inline double force(const Params& p, double overlap, double /*reff*/) { return p.kn * overlap; }
  static inline double energy(const Params& p, double overlap, double /*reff*/) {
    return 0.5 * p.kn * overlap * overlap;
  }
  static void add_step(const Params& p, double, double, StepStiffness& s) {
    s.translational = std::max(s.translational, p.kn);
  }
};

// Tangential: incremental linear spring with a Coulomb cap. History: the shear force F_s.
struct CoulombTangential {
  struct MaterialPart {
    double ks = 1e8;        // N/m
    double friction = 0.5;  // Coulomb coefficient
  };
  struct WallPart {
    double ks = 1e8;
    double friction = 0.0;
  };
  struct Params {
    double ks = 0.0, mu = 0.0;
  };
  static constexpr std::array<Coefficient<MaterialPart, WallPart, Params>, 2> coefficients{{
      {.key = "ks", .material = &MaterialPart::ks, .wall = &WallPart::ks, .param = &Params::ks,
       .pair_mix = PairMix::Stiffness, .wall_mix = WallMix::Stiffness, .range = Range::NonNegative,
       .range_message = "must be >= 0 (N/m)", .fallback_key = "kn"},
      {.key = "friction", .material = &MaterialPart::friction, .wall = &WallPart::friction, .param = &Params::mu,
       .pair_mix = PairMix::Min, .wall_mix = WallMix::Min, .range = Range::NonNegative,
       .range_message = "must be >= 0"},
  }};
  static constexpr int kHistory = 1;  // F_s

  static inline double stiffness(const Params& p) { return p.ks; }
  static inline void force(const Params& p, const ContactKinematics& c, double fn, double* h, double& shear,
                           bool& sliding, double& work) {
    const double du_s = c.vs * c.dt;
    const double fs_old = h[0];
    const double trial = fs_old - p.ks * du_s;
    const double cap = p.mu * fn;
    sliding = std::fabs(trial) > cap;
    const double capped = sliding ? std::copysign(cap, trial) : trial;
    const double out = c.active ? capped : 0.0;
    h[0] = out;
    const double inv_2ks = p.ks > 0.0 ? 0.5 / p.ks : 0.0;
    work = -0.5 * (fs_old + out) * du_s - (out * out - fs_old * fs_old) * inv_2ks;
    shear = out;
  }
  static double elastic_shear(const Params&, const double* h) { return h[0]; }
  static double energy(const Params& p, const double* h) { return p.ks > 0.0 ? h[0] * h[0] / (2.0 * p.ks) : 0.0; }
  static void add_step(const Params& p, double, double, StepStiffness& s) {
    s.translational = std::max(s.translational, p.ks);
    s.lever += p.ks;
  }
};

// Damping: linear dashpots c = 2 zeta sqrt(m* k) on the normal and shear motion. History: the
// last step's dashpot forces (trapezoidal booking). A wall without its own ratios takes the
// disc material's. Lowers the stable step by sqrt(1 + zeta^2) - zeta.
struct ViscousDamping {
  struct MaterialPart {
    double normal_damping_ratio = 0.0;  // fraction of critical, normal dashpot
    double shear_damping_ratio = 0.0;   // fraction of critical, shear dashpot
  };
  struct WallPart {
    double normal_damping_ratio = -1.0;  // < 0: take the disc material's
    double shear_damping_ratio = -1.0;
  };
  struct Params {
    double zn = 0.0, zs = 0.0;
  };
  static constexpr std::array<Coefficient<MaterialPart, WallPart, Params>, 2> coefficients{{
      {.key = "normal_damping_ratio", .material = &MaterialPart::normal_damping_ratio,
       .wall = &WallPart::normal_damping_ratio, .param = &Params::zn, .pair_mix = PairMix::Mean,
       .wall_mix = WallMix::OwnOrDisc, .range = Range::Fraction,
       .range_message = "must be in [0, 1) (fraction of critical damping)"},
      {.key = "shear_damping_ratio", .material = &MaterialPart::shear_damping_ratio,
       .wall = &WallPart::shear_damping_ratio, .param = &Params::zs, .pair_mix = PairMix::Mean,
       .wall_mix = WallMix::OwnOrDisc, .range = Range::Fraction,
       .range_message = "must be in [0, 1) (fraction of critical damping)"},
  }};
  static constexpr int kHistory = 2;  // last normal and shear dashpot forces

  static bool active(const Params& p) { return p.zn > 0.0 || p.zs > 0.0; }
  static inline void force(const Params& p, const ContactKinematics& c, double kn, double ks, bool sliding,
                           double* h, double& fdn, double& fds, double& work) {
    const double cn = 2.0 * p.zn * std::sqrt(kn) * c.root_mstar;
    const double cs = 2.0 * p.zs * std::sqrt(ks) * c.root_mstar;
    // The push along n (positive = apart) opposes the separation velocity vn; the work it does
    // on the bodies is push vn dt, so its dissipation is minus that.
    fdn = c.active ? -cn * c.vn : 0.0;
    fds = (c.active && !sliding) ? -cs * c.vs : 0.0;  // PFC: off while sliding
    work = -0.5 * (h[0] + fdn) * c.vn * c.dt - 0.5 * (h[1] + fds) * (c.vs * c.dt);
    h[0] = fdn;
    h[1] = fds;
  }
  static double energy(const Params&, const double*) { return 0.0; }
  static void add_step(const Params& p, double, double, StepStiffness& s) {
    s.damping_ratio = std::max({s.damping_ratio, p.zn, p.zs});
  }
};

}  // namespace ts::dem
