// Settlement and breakage laws shared by the calibrator (offline) and the runtime (embedded):
// plain C++, no Eigen, no NLopt, no allocation in evaluation.
//
// Settlement S (mm) after N load cycles at deviator stress q: S = F s(N), F = (q / q_ref)^n.
//   log        s = a + b ln N              Indraratna et al. (2001, 2011): ballast settlement
//                                          linear in ln N (ballast_laws.md). For N < 1 the law
//                                          is continued linearly, s = a N, so s(0) = 0.
//   power      s = K1 N^m + K2 N           generalised Shenton (1985): power hardening plus a
//                                          linear (creep-like) term.
//   sato       s = gamma (1 - e^(-alpha N)) + beta N     Sato (1995): initial compaction
//                                          decaying exponentially, then a linear stage.
//   hyperbolic s = N / (A + B N)           hyperbolic (e.g. Sun et al. 2016 style), limit 1/B.
// Breakage B (broken-bond fraction or BBI):
//   breakage_hyperbolic  B = B_inf N / (N_h + N)
//   breakage_log         B = b0 + b1 ln N  (N < 1 continued linearly, B = b0 N)
// Every law is non-decreasing in N for parameters inside its bounds (all >= 0 here), so
// inverse(S) is unique: closed form where it exists, else a safeguarded Newton-bisection.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace ts::laws {

enum class Family : std::uint8_t { Log, Power, Sato, Hyperbolic, BreakageHyperbolic, BreakageLog };

constexpr int kMaxParams = 3;

struct FamilyInfo {
  Family family;
  const char* name;  // as written in files: "log", "power", "sato", "hyperbolic", ...
  int n_params;
  std::array<const char*, kMaxParams> param_names;
  const char* source;
};

const FamilyInfo& info(Family f);
// Parses a family name; returns false if unknown.
bool parse_family(std::string_view name, Family& out);

struct Law {
  Family family = Family::Log;
  std::array<double, kMaxParams> p{};  // in the order of info(family).param_names

  // s(N) and ds/dN at N >= 0 cycles.
  double value(double n) const;
  double derivative(double n) const;
  // d s / d p_k at N (for fitting with analytic gradients); g has n_params entries.
  void param_gradient(double n, double* g) const;
  // The N >= 0 at which s(N) = s; +infinity if the law never reaches s (hyperbolic limit,
  // or a bounded law); 0 for s <= 0.
  double inverse(double s) const;
  // The law c s(N) (c > 0) in the same family: settlement laws are closed under scaling (log,
  // power, Sato scale their amplitudes; hyperbolic divides A and B by c). The calibrator folds
  // condition factors and the strain-to-millimetre conversion into the stored law this way.
  Law scaled(double c) const;
  // Empty when the parameters are usable (finite, inside the family's bounds); else why not.
  std::string check() const;
  // "a=1.5 b=0.8" and back; parse returns an error message, empty on success.
  std::string to_text() const;
  static std::string parse(Family f, std::string_view text, Law& out);
};

// Load factor F = (q / q_ref)^n.
inline double load_factor(double q, double q_ref, double exponent);

}  // namespace ts::laws

#include <cmath>
inline double ts::laws::load_factor(double q, double q_ref, double exponent) {
  return std::pow(q / q_ref, exponent);
}
