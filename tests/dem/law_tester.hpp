// A law tester after Woo's LawTester (which drives two particles along a prescribed relative
// path): the registered contact law, dem::ContactLaw, driven along a prescribed path of
// overlap, tangential slip and relative rotation without a World, bodies or integrator. It
// keeps the contact's history as the kernels do, records what the law returns, and adds up the
// work the path does on the contact (trapezoidal over each increment, as leapfrog books it), so
// a test can check a law's forces and its energy books against closed forms. `impact` gives
// the path inertia instead: a reduced mass m* thrown at the contact (restitution, duration).
#pragma once

#include <cmath>

#include "dem/contact_law.hpp"

namespace ts::test {

class LawTester {
 public:
  static constexpr unsigned kAll = dem::ContactLaw::kDamped | dem::ContactLaw::kRolls;

  // reff: R* of the contact; reduced_mass: m* for the dashpots (kg per m thickness).
  LawTester(const dem::ContactParams& p, double reff, double reduced_mass = 0.0) : p_(p), reff_(reff) {
    root_mstar_ = reduced_mass > 0.0 ? std::sqrt(reduced_mass) : 0.0;
  }

  // One step of length dt ending at `overlap` (m; <= 0: apart), with the tangential slip rate
  // vs of the second body's contact point (m/s) and relative spin (rad/s) over the step. The
  // normal velocity is the overlap's change: vn = -(overlap - previous) / dt.
  const dem::ContactResponse& step(double overlap, double vs, double spin, double dt) {
    dem::ContactKinematics c;
    c.active = overlap > 0.0;
    c.overlap = c.active ? overlap : 0.0;
    c.vn = -(overlap - overlap_) / dt;
    c.vs = vs;
    c.spin = spin;
    c.reff = reff_;
    c.root_mstar = root_mstar_;
    c.dt = dt;
    const dem::ContactResponse last = r_;
    const auto out = dem::ContactLaw::evaluate<kAll>(p_, c, h_);
    r_ = out.r;
    h_ = out.h;
    // The path's work on the contact: push along n against the approach, shear and moment
    // against the second body's slip and rotation (trapezoid over the increment).
    work_ += 0.5 * (last.push + r_.push) * (overlap - overlap_) - 0.5 * (last.shear + r_.shear) * vs * dt -
             0.5 * (last.moment + r_.moment) * spin * dt;
    friction_ += r_.friction;
    viscous_ += r_.viscous;
    rolling_ += r_.rolling;
    overlap_ = overlap;
    return r_;
  }

  // Energy stored in the contact's springs now (the ledger's `strain` for one contact).
  double stored() const {
    return overlap_ > 0.0 ? dem::ContactLaw::stored_energy(p_, overlap_, reff_, h_.data()) : 0.0;
  }
  double work() const { return work_; }
  double friction() const { return friction_; }
  double viscous() const { return viscous_; }
  double rolling() const { return rolling_; }
  double dissipated() const { return friction_ + viscous_ + rolling_; }
  const dem::ContactResponse& last() const { return r_; }

  struct Rebound {
    double restitution = 0.0;  // exit / entry normal speed
    double duration = 0.0;     // s, from touch to separation (interpolated to the crossing)
  };
  // A body of reduced mass m* (set in the constructor) hits the contact head-on at speed v0:
  // m* dvn/dt = push, d(overlap)/dt = -vn, leapfrog with step dt, until the overlap returns to 0.
  Rebound impact(double v0, double dt, double mstar) {
    double vn = -v0, t = 0.0;
    overlap_ = 0.0;
    for (int k = 0; k < 100000000; ++k) {
      const double next = overlap_ - vn * dt;
      if (k > 0 && next <= 0.0) {
        const double frac = overlap_ / (overlap_ - next);  // linear crossing within the step
        return {vn / v0, t + frac * dt};
      }
      step(next, 0.0, 0.0, dt);
      vn += dt * r_.push / mstar;
      t += dt;
    }
    return {};
  }

 private:
  dem::ContactParams p_;
  double reff_ = 0.0, root_mstar_ = 0.0;
  dem::ContactLaw::History h_{};
  dem::ContactResponse r_{};
  double overlap_ = 0.0, work_ = 0.0, friction_ = 0.0, viscous_ = 0.0, rolling_ = 0.0;
};

}  // namespace ts::test
