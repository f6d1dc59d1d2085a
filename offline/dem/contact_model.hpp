// The contact model, composed as LAMMPS's GranularModel composes `pair granular`: one sub-model
// per slot (normal, tangential, damping, rolling; twisting has no meaning in 2D), each a small
// struct in its own file that declares
//   - its coefficients: the TOML key (also the Material / Wall field), how two materials and a
//     disc and a wall mix into the contact's value, the default and the admissible range;
//   - the history it keeps per contact (doubles carried across rebuilds and checkpoints);
//   - its force or moment on a contact and the work it dissipates (one ledger column);
//   - its stored energy;
//   - its share of the stable-step estimate;
//   - for an optional sub-model, whether a contact uses it (kernels without it are selected
//     when no contact does, so an unused law costs nothing).
// The pair and wall kernels call GranularModel::evaluate on the same kinematics; the energy
// ledger, contacts() and the step estimate call the same sub-models on what the kernel stored.
// contact_law.hpp names the sub-models in use: adding a law is its file and that one line.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <type_traits>
#include <utility>
#include <vector>

namespace ts::dem {

// How a contact's stiffness follows from its two bodies.
//  contact: the given k is the contact stiffness. Disc-disc takes the smaller material k,
//           disc-wall takes the wall's k.
//  ball:    PFC2D 4 convention; every ball and wall carries k, contact k = kA kB / (kA + kB).
enum class StiffnessMode { Contact, Ball };

inline double series(double a, double b) { return (a + b) > 0.0 ? a * b / (a + b) : 0.0; }

// Mixing of one coefficient between two materials, and between a wall and a disc's material.
enum class PairMix { Stiffness, Min, Mean };             // Stiffness: min (contact) or series (ball)
enum class WallMix { Stiffness, Min, OwnOrDisc, Disc };  // Stiffness: the wall's (contact) or series
enum class Range { Positive, NonNegative, Fraction };    // > 0, >= 0, [0, 1)

inline double mix_pair(PairMix rule, double a, double b, StiffnessMode mode) {
  switch (rule) {
    case PairMix::Stiffness: return mode == StiffnessMode::Ball ? series(a, b) : std::min(a, b);
    case PairMix::Min: return std::min(a, b);
    case PairMix::Mean: return 0.5 * (a + b);
  }
  return a;
}

// `wall` < 0 means "not given" for OwnOrDisc: the disc's value is taken.
inline double mix_wall(WallMix rule, double wall, double disc, StiffnessMode mode) {
  switch (rule) {
    case WallMix::Stiffness: return mode == StiffnessMode::Ball ? series(wall, disc) : wall;
    case WallMix::Min: return std::min(wall, disc);
    case WallMix::OwnOrDisc: return wall >= 0.0 ? wall : disc;
    case WallMix::Disc: return disc;
  }
  return disc;
}

inline bool in_range(Range r, double v) {
  switch (r) {
    case Range::Positive: return v > 0.0;
    case Range::NonNegative: return v >= 0.0;
    case Range::Fraction: return v >= 0.0 && v < 1.0;
  }
  return false;
}

// One coefficient of a sub-model. `key` is the TOML key of [[material]] and [[wall]] and the
// name of the field in the sub-model's MaterialPart / WallPart. Reading: `required`, else the
// value of `fallback_key` when given, else `fallback`. A wall field of an OwnOrDisc coefficient
// is optional (absent: the disc's); `wall` = nullptr: walls have no such field (WallMix::Disc).
template <class MaterialPart, class WallPart, class Params>
struct Coefficient {
  const char* key;
  double MaterialPart::*material;
  double WallPart::*wall;
  double Params::*param;
  PairMix pair_mix;
  WallMix wall_mix;
  Range range;
  const char* range_message;  // e.g. "must be > 0 (N/m)"
  bool required = false;
  double fallback = 0.0;
  const char* fallback_key = nullptr;
};

// Kinematics of one contact, computed by the kernel (first body A, second body B).
struct ContactKinematics {
  bool active = false;      // the bodies overlap
  double overlap = 0.0;     // >= 0; 0 when not active
  double vn = 0.0;          // relative normal velocity of B w.r.t. A, separating > 0 (m/s)
  double vs = 0.0;          // relative tangential velocity of B's contact point (m/s)
  double spin = 0.0;        // omega_B - omega_A (rad/s)
  double reff = 0.0;        // R* = R_A R_B / (R_A + R_B); a wall: the disc's R
  double root_mstar = 0.0;  // sqrt of the reduced mass (kg^0.5 per m thickness)
  double dt = 0.0;          // the step over which the springs integrate (0: no increment)
};

// What the law returns: push along n (B away from A), shear on B along s, moment on B (-moment
// on A), and the work dissipated this step, by ledger column.
struct ContactResponse {
  double fn = 0.0;  // elastic normal force (>= 0)
  double push = 0.0, shear = 0.0, moment = 0.0;
  double friction = 0.0, viscous = 0.0, rolling = 0.0;
};

// A contact's share of the stable-step estimate of its discs: translational stiffness (the
// largest of the sub-models'), a force spring acting at the lever arm (times r^2 of each
// disc), a moment spring, and the largest critical damping ratio.
struct StepStiffness {
  double translational = 0.0, lever = 0.0, rotational = 0.0, damping_ratio = 0.0;
};

template <class Normal, class Tangential, class Damping, class Rolling>
struct GranularModel {
  // The coefficient fields of every sub-model: Material and Wall derive from these.
  struct MaterialCoefficients : Normal::MaterialPart, Tangential::MaterialPart, Damping::MaterialPart,
                                Rolling::MaterialPart {};
  struct WallCoefficients : Normal::WallPart, Tangential::WallPart, Damping::WallPart, Rolling::WallPart {};
  // A contact's mixed parameters (one per material pair and per wall and material).
  struct Params {
    typename Normal::Params normal;
    typename Tangential::Params tangential;
    typename Damping::Params damping;
    typename Rolling::Params rolling;
  };

  // A sub-model's Params hold its declared coefficients and nothing else (the kernels read
  // them from columns, contact_model.hpp to_columns).
  template <class Sub>
  static constexpr bool params_are_coefficients =
      Sub::coefficients.size() == 0 || sizeof(typename Sub::Params) == Sub::coefficients.size() * sizeof(double);
  static_assert(params_are_coefficients<Normal> && params_are_coefficients<Tangential> &&
                params_are_coefficients<Damping> && params_are_coefficients<Rolling>);

  // History slots, in slot order.
  static constexpr int kTangentialSlot = Normal::kHistory;
  static constexpr int kDampingSlot = kTangentialSlot + Tangential::kHistory;
  static constexpr int kRollingSlot = kDampingSlot + Damping::kHistory;
  static constexpr int kHistory = kRollingSlot + Rolling::kHistory;
  using History = std::array<double, kHistory>;

  // Optional sub-models in use, one bit each: the kernels are instantiated per combination.
  static constexpr unsigned kDamped = 1, kRolls = 2, kOptionalCombinations = 4;
  static unsigned optional_in_use(const Params& p) {
    return (Damping::active(p.damping) ? kDamped : 0u) | (Rolling::active(p.rolling) ? kRolls : 0u);
  }
  // Whether history slot q is read and written by a kernel with optional sub-models `Opt`.
  static constexpr bool slot_used(unsigned opt, int q) {
    if (q >= kDampingSlot && q < kRollingSlot) return (opt & kDamped) != 0;
    if (q >= kRollingSlot) return (opt & kRolls) != 0;
    return true;
  }

  template <class F>
  static void for_each_coefficient(F&& f) {
    Params p;
    for_each_part(p, [&]<class Sub>(std::type_identity<Sub>, typename Sub::Params&) {
      for (const auto& c : Sub::coefficients) f(c);
    });
  }

  static Params mix(const MaterialCoefficients& a, const MaterialCoefficients& b, StiffnessMode mode) {
    Params p;
    for_each_part(p, [&]<class Sub>(std::type_identity<Sub>, typename Sub::Params& out) {
      const typename Sub::MaterialPart &pa = a, &pb = b;
      for (const auto& c : Sub::coefficients) out.*c.param = dem::mix_pair(c.pair_mix, pa.*c.material, pb.*c.material, mode);
    });
    return p;
  }
  static Params mix(const WallCoefficients& w, const MaterialCoefficients& m, StiffnessMode mode) {
    Params p;
    for_each_part(p, [&]<class Sub>(std::type_identity<Sub>, typename Sub::Params& out) {
      const typename Sub::WallPart& pw = w;
      const typename Sub::MaterialPart& pm = m;
      for (const auto& c : Sub::coefficients) {
        out.*c.param = dem::mix_wall(c.wall_mix, c.wall ? pw.*c.wall : 0.0, pm.*c.material, mode);
      }
    });
    return p;
  }

  // What evaluate returns: the response and the contact's updated history.
  struct Outcome {
    ContactResponse r;
    History h;
  };
  // One contact: normal force, then the tangential spring (capped by the normal force), the
  // dashpots (the shear dashpot may depend on sliding) and the rolling moment, from the
  // contact's history `h`. Branch-free, and kinematics, history and result pass by value, so
  // the pair loop (omp simd) keeps them in registers and vectorizes.
  template <unsigned Opt>
  static inline Outcome evaluate(const Params& p, const ContactKinematics c, History h) {
    Outcome o;
    ContactResponse& r = o.r;
    const double kn = Normal::stiffness(p.normal);
    r.fn = c.active ? Normal::force(p.normal, c.overlap, c.reff) : 0.0;
    bool sliding = false;
    double shear = 0.0;
    Tangential::force(p.tangential, c, r.fn, h.data() + kTangentialSlot, shear, sliding, r.friction);
    double push = r.fn;
    r.viscous = 0.0;
    if constexpr ((Opt & kDamped) != 0) {
      double fdn = 0.0, fds = 0.0;
      Damping::force(p.damping, c, kn, Tangential::stiffness(p.tangential), sliding, h.data() + kDampingSlot, fdn,
                     fds, r.viscous);
      push += fdn;
      shear += fds;
    }
    r.push = push;
    r.shear = shear;
    r.moment = 0.0;
    r.rolling = 0.0;
    if constexpr ((Opt & kRolls) != 0) {
      Rolling::moment(p.rolling, c, r.fn, kn, h.data() + kRollingSlot, r.moment, r.rolling);
    }
    o.h = h;
    return o;
  }

  // Parameter tables as the kernels read them: value q of contact type k (a material pair, or
  // a wall and a material) at columns[q * types + k], q over the declared coefficients in slot
  // order. (A gather from an array of Params structs does not vectorize; one from columns does.)
  static constexpr std::size_t kColumns = Normal::coefficients.size() + Tangential::coefficients.size() +
                                          Damping::coefficients.size() + Rolling::coefficients.size();
  static void to_columns(const std::vector<Params>& table, std::vector<double>& columns) {
    const std::size_t types = table.size();
    columns.assign(kColumns * types, 0.0);
    for (std::size_t k = 0; k < types; ++k) {
      std::size_t q = 0;
      Params p = table[k];
      for_each_part(p, [&]<class Sub>(std::type_identity<Sub>, typename Sub::Params& in) {
        for (const auto& c : Sub::coefficients) columns[q++ * types + k] = in.*c.param;
      });
    }
  }
  static inline Params from_columns(const double* __restrict columns, std::size_t types, std::size_t k) {
    Params p;
    std::size_t q = 0;
    for_each_part(p, [&]<class Sub>(std::type_identity<Sub>, typename Sub::Params& out) {
      for (const auto& c : Sub::coefficients) out.*c.param = columns[q++ * types + k];
    });
    return p;
  }

  // The kernels' entry: scalars in and out, parameters from the columns (or, `Single`, the one
  // contact type's `single`, read before the loop so that what follows from it is hoisted),
  // history read from and written to the per-contact slot arrays hist[q][e]. (In an omp simd
  // loop body every aggregate local becomes a per-lane array in memory, which stops the
  // vectorizer; the aggregates live in here instead.)
  template <unsigned Opt, bool Single>
  static inline void evaluate_at(const Params& single, const double* __restrict columns, std::size_t types,
                                 std::size_t k, double* const* hist, std::size_t e, bool active, double overlap,
                                 double vn, double vs, double spin, double reff, double root_mstar, double dt,
                                 double& push, double& shear, double& moment, double& friction, double& viscous,
                                 double& rolling) {
    Params p;
    if constexpr (Single) {
      p = single;
    } else {
      p = from_columns(columns, types, k);
    }
    History h;
    for (int q = 0; q < kHistory; ++q) h[static_cast<std::size_t>(q)] = slot_used(Opt, q) ? hist[q][e] : 0.0;
    const Outcome o = evaluate<Opt>(p, ContactKinematics{active, overlap, vn, vs, spin, reff, root_mstar, dt}, h);
    for (int q = 0; q < kHistory; ++q) {
      if (slot_used(Opt, q)) hist[q][e] = o.h[static_cast<std::size_t>(q)];
    }
    push = o.r.push;
    shear = o.r.shear;
    moment = o.r.moment;
    friction = o.r.friction;
    viscous = o.r.viscous;
    rolling = o.r.rolling;
  }

  // Elastic normal force and stored energy of a contact at `overlap` (>= 0) with history `h`.
  static double normal_force(const Params& p, double overlap, double reff) {
    return Normal::force(p.normal, overlap, reff);
  }
  static double stored_energy(const Params& p, double overlap, double reff, const double* h) {
    const double kn = Normal::stiffness(p.normal);
    return Normal::energy(p.normal, overlap, reff) + Tangential::energy(p.tangential, h + kTangentialSlot) +
           Damping::energy(p.damping, h + kDampingSlot) + Rolling::energy(p.rolling, kn, reff, h + kRollingSlot);
  }

  // The elastic shear force the tangential sub-model holds (ContactView::fs).
  static double shear_force(const Params& p, const double* h) {
    return Tangential::elastic_shear(p.tangential, h + kTangentialSlot);
  }

  static StepStiffness step_stiffness(const Params& p, double reff) {
    StepStiffness s;
    const double kn = Normal::stiffness(p.normal);
    Normal::add_step(p.normal, kn, reff, s);
    Tangential::add_step(p.tangential, kn, reff, s);
    Damping::add_step(p.damping, kn, reff, s);
    Rolling::add_step(p.rolling, kn, reff, s);
    return s;
  }

 private:
  // f(std::type_identity<Sub>{}, Sub's part of p) for each slot, in slot order.
  template <class F>
  static void for_each_part(Params& p, F&& f) {
    f(std::type_identity<Normal>{}, p.normal);
    f(std::type_identity<Tangential>{}, p.tangential);
    f(std::type_identity<Damping>{}, p.damping);
    f(std::type_identity<Rolling>{}, p.rolling);
  }
};

// The empty sub-model of an optional slot (no coefficients, no history, never active), e.g.
// `NoSubModel<struct RollingSlot>`; the tag keeps the parts of two empty slots distinct types.
template <class SlotTag>
struct NoSubModel {
  struct MaterialPart {};
  struct WallPart {};
  struct Params {};
  static constexpr std::array<Coefficient<MaterialPart, WallPart, Params>, 0> coefficients{};
  static constexpr int kHistory = 0;
  static bool active(const Params&) { return false; }
  static double energy(const Params&, const double*) { return 0.0; }
  static double energy(const Params&, double, double, const double*) { return 0.0; }
  static void add_step(const Params&, double, double, StepStiffness&) {}
  // Never called (never active), but the kernels for every combination of optional slots
  // are instantiated.
  template <class... A>
  static void force(A&&...) {}
  template <class... A>
  static void moment(A&&...) {}
};

}  // namespace ts::dem
