// Plane-strain constitutive models of the FE subgrade: linear elastic, and elastic-perfectly
// plastic Mohr-Coulomb with non-associated flow and a tension cut-off, returned in principal
// stresses (the out-of-plane sigma_zz carried). Sign convention: tension positive; principal
// stresses ordered s1 >= s2 >= s3 (s1 the least compressive).
//   yield      f = (s1 - s3) + (s1 + s3) sin(phi) - 2 c cos(phi)
//   potential  g = (s1 - s3) + (s1 + s3) sin(psi)
// Return mapping after de Souza Neto, Peric & Owen (2008), Computational Methods for
// Plasticity, section 8.2 (main plane, the two edges, the apex), as summarised in
// shared/reference/research/numerics.md section 5.3. Tension cut-off: s1 <= sigma_t applied
// after the Mohr-Coulomb return (plane s1 = sigma_t and its corners); sigma_t defaults to the
// apex c cot(phi), i.e. no cut-off beyond Mohr-Coulomb.
#pragma once

#include <array>
#include <string>

namespace ts::fem {

struct Material {
  enum class Model { Elastic, MohrCoulomb };
  Model model = Model::MohrCoulomb;
  double E = 45e6, nu = 0.32, density = 1850.0;               // seed paper's subgrade
  double cohesion = 17e3, friction_deg = 14.0, dilation_deg = 4.0;
  double tension_cutoff = -1.0;  // Pa; < 0 (absent): the apex c cot(phi); 0: no tensile strength

  double bulk() const { return E / (3.0 * (1.0 - 2.0 * nu)); }
  double shear() const { return E / (2.0 * (1.0 + nu)); }
  double constrained() const { return bulk() + 4.0 * shear() / 3.0; }  // M = K + 4G/3
  double vp() const;  // P-wave speed sqrt(M / rho)
  double vs() const;  // S-wave speed sqrt(G / rho)
  double apex() const;  // c cot(phi), +inf for phi = 0
  double tension_limit() const;
  // Empty when usable, else what is wrong (names the parameter).
  std::string check() const;
};

// Stress state at an integration point: sxx, syy, sxy, szz (Pa, tension positive), and the
// plastic strain tensor (xx, yy, xy engineering/2 = tensor, zz) accumulated, with the equivalent
// plastic strain sqrt(2/3 e:e) of the deviatoric increments summed.
struct StressPoint {
  std::array<double, 4> s{};    // xx, yy, xy, zz
  std::array<double, 4> ep{};   // xx, yy, xy (tensor), zz
  double ep_eq = 0.0;
};

// Constants of the return mapping, computed once per material (trigonometry and moduli).
struct Constants {
  bool plastic = true;
  double K = 0, G = 0, E = 0, nu = 0, sin_phi = 0, cos_phi = 0, sin_psi = 0, two_c_cos = 0, apex = 0, tension = 0, cohesion = 0;
};
Constants constants(const Material& m);

// One strain increment (dexx, deyy, dgxy = 2 dexy engineering shear; dezz = 0, plane strain).
// Returns true when the step was plastic.
bool update_stress(const Constants& k, StressPoint& p, double dexx, double deyy, double dgxy);
inline bool update_stress(const Material& m, StressPoint& p, double dexx, double deyy, double dgxy) {
  return update_stress(constants(m), p, dexx, deyy, dgxy);
}

// The principal-space return alone (for tests): trial principal stresses s (any order) ->
// returned, same order. Returns 0 elastic, 1 main plane, 2 edge, 3 apex, 4 tension.
int return_principal(const Material& m, std::array<double, 3>& s);
int return_principal(const Constants& k, std::array<double, 3>& s);

}  // namespace ts::fem
