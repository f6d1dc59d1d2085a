// Materials and the rules that turn two bodies' properties into one contact's parameters.
#pragma once

#include <string>
#include <vector>

namespace ts::dem {

struct Material {
  std::string name;
  double density = 2700.0;            // kg/m^3 (discs are 1 m thick: mass = density * pi r^2)
  double kn = 1e8;                    // N/m
  double ks = 1e8;                    // N/m
  double friction = 0.5;              // Coulomb coefficient
  double normal_damping_ratio = 0.0;  // fraction of critical, normal dashpot
  double shear_damping_ratio = 0.0;   // fraction of critical, shear dashpot
  double rolling_friction = 0.0;      // mu_r of the rolling resistance (contact_rolling.hpp); 0 = none
  double rolling_stiffness = 2.25;    // c_r in k_r = c_r k_n mu_r^2 R*^2 (Ai et al. 2011)
};

// How a contact's stiffness follows from its two bodies.
//  contact: the given k is the contact stiffness. Disc-disc takes the smaller material k,
//           disc-wall takes the wall's k.
//  ball:    PFC2D 4 convention; every ball and wall carries k, contact k = kA kB / (kA + kB).
enum class StiffnessMode { Contact, Ball };

struct ContactParams {
  double kn = 0.0;
  double ks = 0.0;
  double friction = 0.0;
  double normal_damping_ratio = 0.0;
  double shear_damping_ratio = 0.0;
  double rolling_friction = 0.0;   // mu_r
  double rolling_stiffness = 0.0;  // c_r
};

inline double series(double a, double b) { return (a + b) > 0.0 ? a * b / (a + b) : 0.0; }

// Disc-disc: friction and rolling friction min(muA, muB); damping ratios and the rolling
// stiffness prefactor averaged.
inline ContactParams combine_discs(const Material& a, const Material& b, StiffnessMode mode) {
  ContactParams p;
  if (mode == StiffnessMode::Ball) {
    p.kn = series(a.kn, b.kn);
    p.ks = series(a.ks, b.ks);
  } else {
    p.kn = a.kn < b.kn ? a.kn : b.kn;
    p.ks = a.ks < b.ks ? a.ks : b.ks;
  }
  p.friction = a.friction < b.friction ? a.friction : b.friction;
  p.normal_damping_ratio = 0.5 * (a.normal_damping_ratio + b.normal_damping_ratio);
  p.shear_damping_ratio = 0.5 * (a.shear_damping_ratio + b.shear_damping_ratio);
  p.rolling_friction = a.rolling_friction < b.rolling_friction ? a.rolling_friction : b.rolling_friction;
  p.rolling_stiffness = 0.5 * (a.rolling_stiffness + b.rolling_stiffness);
  return p;
}

}  // namespace ts::dem
