#include "fem/material.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ts::fem {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();

using V3 = std::array<double, 3>;

double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Elastic matrix in principal space times a vector.
V3 Dmul(double K, double G, const V3& v) {
  const double l = K - 2.0 * G / 3.0, d = K + 4.0 * G / 3.0;
  return {d * v[0] + l * (v[1] + v[2]), d * v[1] + l * (v[0] + v[2]), d * v[2] + l * (v[0] + v[1])};
}

}  // namespace

double Material::vp() const { return std::sqrt(constrained() / density); }
double Material::vs() const { return std::sqrt(shear() / density); }
double Material::apex() const {
  const double phi = friction_deg * kPi / 180.0;
  return phi > 0.0 ? cohesion / std::tan(phi) : kInf;
}
double Material::tension_limit() const { return tension_cutoff < 0.0 ? apex() : std::min(tension_cutoff, apex()); }

std::string Material::check() const {
  if (!(E > 0.0)) return "E must be > 0";
  if (!(nu > -1.0 && nu < 0.5)) return "nu must be in (-1, 0.5)";
  if (!(density > 0.0)) return "density must be > 0";
  if (model == Model::MohrCoulomb) {
    if (!(cohesion >= 0.0)) return "cohesion must be >= 0";
    if (!(friction_deg >= 0.0 && friction_deg < 90.0)) return "friction_deg must be in [0, 90)";
    if (!(dilation_deg >= 0.0 && dilation_deg <= friction_deg)) return "dilation_deg must be in [0, friction_deg]";
    if (cohesion == 0.0 && friction_deg == 0.0) return "cohesion and friction_deg cannot both be 0";
  }
  return {};
}

Constants constants(const Material& m) {
  Constants k;
  k.plastic = m.model == Material::Model::MohrCoulomb;
  k.K = m.bulk();
  k.G = m.shear();
  k.E = m.E;
  k.nu = m.nu;
  k.sin_phi = std::sin(m.friction_deg * kPi / 180.0);
  k.cos_phi = std::cos(m.friction_deg * kPi / 180.0);
  k.sin_psi = std::sin(m.dilation_deg * kPi / 180.0);
  k.two_c_cos = 2.0 * m.cohesion * k.cos_phi;
  k.apex = m.apex();
  k.tension = m.tension_limit();
  k.cohesion = m.cohesion;
  return k;
}

int return_principal(const Material& m, V3& s_in) { return return_principal(constants(m), s_in); }

int return_principal(const Constants& m, V3& s_in) {
  // Order s1 >= s2 >= s3, remembering where each came from.
  std::array<int, 3> idx = {0, 1, 2};
  if (s_in[idx[0]] < s_in[idx[1]]) std::swap(idx[0], idx[1]);
  if (s_in[idx[1]] < s_in[idx[2]]) std::swap(idx[1], idx[2]);
  if (s_in[idx[0]] < s_in[idx[1]]) std::swap(idx[0], idx[1]);
  V3 s = {s_in[idx[0]], s_in[idx[1]], s_in[idx[2]]};
  const double K = m.K, G = m.G;
  const double sp = m.sin_phi, ss = m.sin_psi;
  const double c2 = m.two_c_cos;
  auto f = [&](double a, double b) { return (a - b) + (a + b) * sp - c2; };  // plane in (a >= b)
  int kind = 0;
  const double tol = 1e-12 * (std::fabs(s[0]) + std::fabs(s[2]) + m.cohesion + 1.0);
  if (f(s[0], s[2]) > tol) {
    const V3 a = {1.0 + sp, 0.0, -(1.0 - sp)};
    const V3 b = {1.0 + ss, 0.0, -(1.0 - ss)};
    const V3 Db = Dmul(K, G, b);
    const double A = dot(a, Db);
    const double ftr = f(s[0], s[2]);
    V3 r = {s[0] - ftr / A * Db[0], s[1] - ftr / A * Db[1], s[2] - ftr / A * Db[2]};
    kind = 1;
    if (!(r[0] >= r[1] - tol && r[1] >= r[2] - tol)) {
      // Edge: s1 = s2 (second plane in s2, s3) when the return overshot s2 from above, else
      // s2 = s3 (second plane in s1, s2).
      const bool upper = r[1] > r[0];
      const V3 a2 = upper ? V3{0.0, 1.0 + sp, -(1.0 - sp)} : V3{1.0 + sp, -(1.0 - sp), 0.0};
      const V3 b2 = upper ? V3{0.0, 1.0 + ss, -(1.0 - ss)} : V3{1.0 + ss, -(1.0 - ss), 0.0};
      const V3 Db2 = Dmul(K, G, b2);
      const double A11 = A, A12 = dot(a, Db2), A21 = dot(a2, Db), A22 = dot(a2, Db2);
      const double f2 = upper ? f(s[1], s[2]) : f(s[0], s[1]);
      const double det = A11 * A22 - A12 * A21;
      const double g1 = (ftr * A22 - A12 * f2) / det, g2 = (A11 * f2 - A21 * ftr) / det;
      r = {s[0] - g1 * Db[0] - g2 * Db2[0], s[1] - g1 * Db[1] - g2 * Db2[1], s[2] - g1 * Db[2] - g2 * Db2[2]};
      kind = 2;
      if (!(g1 >= -tol && g2 >= -tol && r[0] >= r[1] - tol && r[1] >= r[2] - tol)) {
        const double ap = m.apex;  // only reached with phi > 0
        r = {ap, ap, ap};
        kind = 3;
      }
    }
    s = r;
  }
  // Tension cut-off s1 <= t: return on the plane s1 = t (flow along its normal), then its corners.
  const double t = m.tension;
  if (s[0] > t) {
    const double d = K + 4.0 * G / 3.0, l = K - 2.0 * G / 3.0;
    const double dg = (s[0] - t) / d;
    V3 r = {t, s[1] - l * dg, s[2] - l * dg};
    if (r[1] > t) {
      // Corner s1 = s2 = t: two planes, flow along both normals.
      const double g = (s[0] + s[1] - 2.0 * t) / (d + l);
      r = {t, t, s[2] - 2.0 * l * g};
      if (r[2] > t) r = {t, t, t};
    }
    s = r;
    kind = 4;
  }
  for (int k = 0; k < 3; ++k) s_in[idx[k]] = s[k];
  return kind;
}

bool update_stress(const Constants& m, StressPoint& p, double dexx, double deyy, double dgxy) {
  const double K = m.K, G = m.G;
  const double l = K - 2.0 * G / 3.0, d = K + 4.0 * G / 3.0;
  const double ev = dexx + deyy;
  double sxx = p.s[0] + d * dexx + l * deyy;
  double syy = p.s[1] + d * deyy + l * dexx;
  double sxy = p.s[2] + G * dgxy;
  double szz = p.s[3] + l * ev;
  if (!m.plastic) {
    p.s = {sxx, syy, sxy, szz};
    return false;
  }
  // In-plane principal stresses and direction; sigma_zz is the third principal stress.
  const double c = 0.5 * (sxx + syy), h = 0.5 * (sxx - syy);
  const double r = std::sqrt(h * h + sxy * sxy);
  V3 s = {c + r, c - r, szz};
  const V3 tr = s;
  const int kind = return_principal(m, s);
  if (kind == 0) {
    p.s = {sxx, syy, sxy, szz};
    return false;
  }
  // Rebuild with the trial's principal directions (isotropic elasticity keeps them).
  const double cos2 = r > 0.0 ? h / r : 1.0, sin2 = r > 0.0 ? sxy / r : 0.0;
  const double cn = 0.5 * (s[0] + s[1]), rn = 0.5 * (s[0] - s[1]);
  p.s = {cn + rn * cos2, cn - rn * cos2, rn * sin2, s[2]};
  // Plastic strain increment = D^-1 (trial - returned), in principal space, rotated back.
  const V3 ds = {tr[0] - s[0], tr[1] - s[1], tr[2] - s[2]};
  const double E = m.E, nu = m.nu;
  // Compliance in principal space: e_i = (ds_i - nu (ds_j + ds_k)) / E.
  const V3 de = {(ds[0] - nu * (ds[1] + ds[2])) / E, (ds[1] - nu * (ds[0] + ds[2])) / E, (ds[2] - nu * (ds[0] + ds[1])) / E};
  const double ec = 0.5 * (de[0] + de[1]), er = 0.5 * (de[0] - de[1]);
  const double exx = ec + er * cos2, eyy = ec - er * cos2, exy = er * sin2, ezz = de[2];
  p.ep[0] += exx;
  p.ep[1] += eyy;
  p.ep[2] += exy;
  p.ep[3] += ezz;
  const double em = (exx + eyy + ezz) / 3.0;
  const double dxx = exx - em, dyy = eyy - em, dzz = ezz - em;
  p.ep_eq += std::sqrt(2.0 / 3.0 * (dxx * dxx + dyy * dyy + dzz * dzz + 2.0 * exy * exy));
  return true;
}

}  // namespace ts::fem
