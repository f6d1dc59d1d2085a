// Linear contact law (Cundall & Strack 1979; PFC "linear" model): F_n = k_n * overlap with no
// tension, incremental shear F_s <- F_s - k_s * dU_s capped by Coulomb friction mu * F_n, and
// optional normal/shear dashpots. One law for disc-disc and disc-wall contacts, so both share
// the same physics (LAMMPS GRANULAR practice). It knows nothing of how pairs are found.
#pragma once

#include <cmath>

namespace ts::dem {

struct LinearLaw {
  double kn, ks, mu;
  double cn, cs;  // dashpot coefficients (N s/m); 0 = none

  // overlap >= 0; vn = relative normal velocity (positive = separating); vs = relative
  // tangential velocity of the second body's contact point w.r.t. the first (along s).
  // fs is the stored elastic shear force, fdn/fds the dashpot forces of the previous step
  // (all updated in place). Returns the total (elastic + dashpot) normal push and shear force,
  // and the energy dissipated in this step by slip and by the dashpots.
  //
  // Dissipation is the trapezoidal work over the step's displacement increment, which is
  // exactly the work leapfrog puts into kinetic energy (sum_k f^k (u^{k-1/2} + u^{k+1/2}) dt/2
  // re-indexed), so the ledger closes to O(dt^2): slip = -(fs_old + fs_new)/2 dU_s - change in
  // stored shear energy; dashpot = -(fd_old + fd_new)/2 dU.
  struct Result {
    double fn;  // compressive magnitude along n (pushes the bodies apart)
    double ft;  // shear force on the second body along s
    double slip_work;
    double viscous_work;
  };

  // `active` = the bodies overlap. An inactive contact returns zero force and resets its state;
  // the same trapezoidal formulas then book the work of the last step's forces and the release
  // of the stored shear energy. Written without branches so the pair loop vectorizes.
  inline Result apply(bool active, double overlap, double vn, double vs, double dt, double& fs,
                      double& fdn, double& fds) const {
    Result r;
    linear_contact(kn, ks, mu, cn, cs, active, overlap, vn, vs, dt, fs, fdn, fds, r.fn, r.ft,
                   r.slip_work, r.viscous_work);
    return r;
  }

  // The same law on plain scalars (no aggregates), for the vectorized pair loop.
  static inline void linear_contact(double kn, double ks, double mu, double cn, double cs,
                                    bool active, double overlap, double vn, double vs, double dt,
                                    double& fs, double& fdn, double& fds, double& push,
                                    double& shear, double& slip_work, double& viscous_work) {
    const double fn_el = active ? kn * overlap : 0.0;
    const double du_s = vs * dt;
    const double fs_old = fs;
    const double trial = fs_old - ks * du_s;
    const double cap = mu * fn_el;
    const bool sliding = std::fabs(trial) > cap;
    const double capped = sliding ? std::copysign(cap, trial) : trial;
    const double out_fs = active ? capped : 0.0;
    fs = out_fs;
    const double inv_2ks = ks > 0.0 ? 0.5 / ks : 0.0;
    slip_work = -0.5 * (fs_old + out_fs) * du_s - (out_fs * out_fs - fs_old * fs_old) * inv_2ks;
    // Dashpot push along n (positive = apart) opposes the separation velocity vn; the work it
    // does on the bodies is push * vn dt, so its dissipation is minus that.
    const double fdn_new = active ? -cn * vn : 0.0;
    const double fds_new = (active && !sliding) ? -cs * vs : 0.0;  // PFC: off while sliding
    viscous_work = -0.5 * (fdn + fdn_new) * vn * dt - 0.5 * (fds + fds_new) * du_s;
    fdn = fdn_new;
    fds = fds_new;
    push = fn_el + fdn_new;
    shear = out_fs + fds_new;
  }
};

// Dashpot coefficient c = 2 zeta sqrt(m* k) for a critical damping ratio zeta.
inline double dashpot(double zeta, double k, double reduced_mass) {
  return zeta > 0.0 ? 2.0 * zeta * std::sqrt(k * reduced_mass) : 0.0;
}

}  // namespace ts::dem
