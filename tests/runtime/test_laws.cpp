// Settlement and breakage laws: closed forms, inverses, derivatives (runtime/laws).
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "laws/laws.hpp"

using ts::laws::Family;
using ts::laws::Law;

namespace {
std::vector<Law> sample_laws() {
  return {
      {Family::Log, {2.0, 1.5, 0.0}},            // S = 2 + 1.5 ln N (mm)
      {Family::Power, {1.2, 0.25, 1e-5}},        // S = 1.2 N^0.25 + 1e-5 N
      {Family::Sato, {8.0, 1e-3, 2e-5}},         // S = 8 (1 - e^(-N/1000)) + 2e-5 N
      {Family::Hyperbolic, {50.0, 0.08, 0.0}},   // S = N / (50 + 0.08 N), limit 12.5 mm
      {Family::BreakageHyperbolic, {0.12, 2e4, 0.0}},
      {Family::BreakageLog, {0.01, 0.004, 0.0}},
  };
}
}  // namespace

TEST_CASE("laws evaluate their closed forms", "[laws]") {
  const auto L = sample_laws();
  CHECK(L[0].value(1000.0) == Approx(2.0 + 1.5 * std::log(1000.0)).epsilon(1e-14));
  CHECK(L[0].value(0.5) == Approx(1.0).epsilon(1e-14));  // continued linearly below N = 1
  CHECK(L[1].value(1e4) == Approx(1.2 * 10.0 + 0.1).epsilon(1e-14));
  CHECK(L[2].value(1000.0) == Approx(8.0 * (1.0 - std::exp(-1.0)) + 0.02).epsilon(1e-14));
  CHECK(L[3].value(1e9) == Approx(12.5).epsilon(1e-6));
  CHECK(L[4].value(2e4) == Approx(0.06).epsilon(1e-14));  // half of B_inf at N = N_h
  for (const Law& l : L) CHECK(l.value(0.0) == 0.0);
}

TEST_CASE("inverse: S(N(S)) = S and N(S(N)) = N", "[laws]") {
  for (const Law& l : sample_laws()) {
    INFO(ts::laws::info(l.family).name);
    for (double n : {0.3, 1.0, 7.0, 120.0, 5e3, 1e5, 4e6}) {
      const double s = l.value(n);
      // The root find stops at 1e-15 relative in N; S(N(S)) then differs from S by round-off
      // (1e-12 allows the exp/log and pow evaluations). N(S) is worse conditioned by the factor
      // S / (N S'(N)), up to ~6e3 for the hyperbolic law at N = 4e6 (12.5 / 2e-3): 1e-9.
      CHECK(l.value(l.inverse(s)) == Approx(s).epsilon(1e-12));
      CHECK(l.inverse(s) == Approx(n).epsilon(1e-9));
    }
    CHECK(l.inverse(0.0) == 0.0);
    CHECK(l.inverse(-1.0) == 0.0);
  }
  // Bounded laws never reach a value above their limit.
  CHECK(std::isinf(sample_laws()[3].inverse(12.5)));
  CHECK(std::isinf(sample_laws()[4].inverse(0.2)));
}

TEST_CASE("derivatives match central finite differences", "[laws]") {
  for (const Law& l : sample_laws()) {
    INFO(ts::laws::info(l.family).name);
    for (double n : {3.0, 150.0, 2e4, 3e6}) {
      // Central difference: truncation h^2 S'''/6 ~ 1e-10 relative for h = 1e-5 N on these
      // smooth laws, round-off eps S / h ~ 1e-11 relative: 1e-6 is well clear of both.
      const double h = 1e-5 * n;
      const double fd = (l.value(n + h) - l.value(n - h)) / (2 * h);
      CHECK(l.derivative(n) == Approx(fd).epsilon(1e-6));
      // Parameter gradient.
      const int k = ts::laws::info(l.family).n_params;
      double g[3];
      l.param_gradient(n, g);
      for (int i = 0; i < k; ++i) {
        Law a = l, b = l;
        const double hp = 1e-6 * std::max(1e-8, std::fabs(l.p[static_cast<std::size_t>(i)]));
        a.p[static_cast<std::size_t>(i)] += hp;
        b.p[static_cast<std::size_t>(i)] -= hp;
        const double fdp = (a.value(n) - b.value(n)) / (2 * hp);
        // FD round-off ~ eps |s| / hp sets the margin.
        CHECK(g[i] == Approx(fdp).epsilon(1e-5).margin(1e-15 * std::fabs(l.value(n)) / hp));
      }
    }
  }
}

TEST_CASE("parameters round-trip as text and are checked", "[laws]") {
  for (const Law& l : sample_laws()) {
    Law back;
    CHECK(Law::parse(l.family, l.to_text(), back).empty());
    for (int i = 0; i < 3; ++i) CHECK(back.p[static_cast<std::size_t>(i)] == l.p[static_cast<std::size_t>(i)]);
  }
  Law out;
  CHECK_THAT(Law::parse(Family::Log, "a=1", out), Catch::Contains("b is missing"));
  CHECK_THAT(Law::parse(Family::Log, "a=1 b=x", out), Catch::Contains("not a number"));
  CHECK_THAT(Law::parse(Family::Log, "a=1 b=2 c=3", out), Catch::Contains("unknown parameter"));
  CHECK_THAT(Law::parse(Family::Log, "a=1 b=-2", out), Catch::Contains("must be >= 0"));
  CHECK_THAT(Law::parse(Family::Hyperbolic, "A=0 B=1", out), Catch::Contains("A must be > 0"));
  Family f;
  CHECK(ts::laws::parse_family("sato", f));
  CHECK(f == Family::Sato);
  CHECK_FALSE(ts::laws::parse_family("linear", f));
}

TEST_CASE("scaled(c) is c times the law, in the same family", "[laws]") {
  for (const Law& l : sample_laws()) {
    INFO(ts::laws::info(l.family).name);
    const Law k = l.scaled(2.5);
    CHECK(k.family == l.family);
    CHECK(k.check().empty());
    for (double n : {0.5, 1.0, 30.0, 1e4, 1e6}) CHECK(k.value(n) == Approx(2.5 * l.value(n)).epsilon(1e-14));
  }
}
