// Parallel bonds (2D Potyondy & Cundall 2004, Int. J. Rock Mech. Min. Sci. 41:1329; PFC
// "linearpbond"), unit thickness t = 1 m. A bond of radius R = lambda min(RA, RB) has area
// A = 2 R t and moment of inertia I = (2/3) R^3 t. It is created stress-free and acts in
// parallel with the linear contact. Each step:
//   Fn += kn A dUn (tension positive),  Fs -= ks A dUs,  M -= kn I dtheta,
// and it breaks in tension when sigma = Fn/A + |M| R/I >= sigma_c, else in shear when
// tau = |Fs|/A >= tau_c (constant, or Mohr-Coulomb tau_c = c - (Fn/A) tan(phi)).
// Bond stiffnesses kn, ks are stress per displacement (N/m^3), the PFC reading of the seed
// paper's 6.25e10 (numerics.md section 0).
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

namespace ts::dem {

// Bond cross-section per unit thickness: A = 2 R t, R = lambda min(RA, RB), t = 1 m. A bond
// stiffness given per bond (N/m, the other reading of the seed paper's value) is k / A in N/m^3.
inline double bond_area(double lambda, double ra, double rb) { return 2.0 * lambda * std::min(ra, rb); }

// Energy stored in a bond's springs (J/m): Fn^2 / 2 kn A + Fs^2 / 2 ks A + M^2 / 2 kn I, from the
// springs' stiffnesses knA = kn A, ksA = ks A (0: no shear spring) and knI = kn I. One formula for
// the bond kernel's released energy and the ledger's bond_strain (World::bond_energy).
inline double bond_stored_energy(double fn, double fs, double m, double knA, double ksA, double knI) {
  return fn * fn / (2.0 * knA) + (ksA > 0.0 ? fs * fs / (2.0 * ksA) : 0.0) + m * m / (2.0 * knI);
}

// Lost: retired with a disc that left the world's domain (World::retire_lost); not a break.
enum class BondBreak : std::uint8_t { Intact = 0, Tension = 1, Shear = 2, Lost = 3 };

struct BondEvent {
  std::int64_t step = 0;
  double time = 0.0;
  std::int64_t disc_a = 0, disc_b = 0;  // user ids
  BondBreak mode = BondBreak::Intact;
  double x = 0.0, y = 0.0;              // bond centre
  std::int64_t grain = -1;
  double sigma = 0.0, tau = 0.0;        // edge stresses at the break (Pa)
  // The cause: the bond's forces at the break (tension-positive normal force, shear force, N per
  // metre; moment, N m per metre) and the share of sigma carried by bending, |M| R / I / sigma
  // (near 1: a bending break; near 0: a pull-out). 0 for shear breaks under compression.
  double fn = 0.0, fs = 0.0, moment = 0.0;
  double bending_share = 0.0;
};

// Structure of arrays over bonds. Discs are referred to by their permanent tags (creation
// index), so reordering the discs does not touch the bonds.
struct Bonds {
  std::vector<std::int32_t> tag_a, tag_b;
  std::vector<double> kn, ks;                 // N/m^3
  std::vector<double> tensile_strength;       // Pa
  std::vector<double> shear_strength;         // Pa (cohesion when friction_deg > 0)
  std::vector<double> friction_deg;           // Mohr-Coulomb bond friction angle; 0 = constant
  std::vector<double> radius_multiplier;
  std::vector<std::int64_t> grain;
  // State.
  std::vector<double> fn, fs, moment;         // tension-positive normal force, shear, moment
  std::vector<std::uint8_t> state;            // BondBreak
  // Derived geometry (set by World::initialize from the disc radii).
  std::vector<double> radius, area, inertia;

  std::size_t size() const { return tag_a.size(); }
  std::size_t add(std::int32_t a, std::int32_t b, double k_n, double k_s, double sigma_c,
                  double tau_c, double lambda, std::int64_t grain_id, double phi_deg = 0.0) {
    tag_a.push_back(a);
    tag_b.push_back(b);
    kn.push_back(k_n);
    ks.push_back(k_s);
    tensile_strength.push_back(sigma_c);
    shear_strength.push_back(tau_c);
    friction_deg.push_back(phi_deg);
    radius_multiplier.push_back(lambda);
    grain.push_back(grain_id);
    fn.push_back(0.0);
    fs.push_back(0.0);
    moment.push_back(0.0);
    state.push_back(0);
    radius.push_back(0.0);
    area.push_back(0.0);
    inertia.push_back(0.0);
    return size() - 1;
  }
  std::size_t intact() const { return count(BondBreak::Intact); }
  std::size_t count(BondBreak s) const {
    std::size_t n = 0;
    for (std::uint8_t v : state) n += v == static_cast<std::uint8_t>(s);
    return n;
  }
};

}  // namespace ts::dem
