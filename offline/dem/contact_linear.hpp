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

  inline Result apply(double overlap, double vn, double vs, double dt, double& fs, double& fdn,
                      double& fds) const {
    const double fn_el = kn * overlap;
    const double du_s = vs * dt;
    const double fs_old = fs;
    const double trial = fs_old - ks * du_s;
    const double cap = mu * fn_el;
    double out_fs = trial;
    bool sliding = false;
    if (std::fabs(trial) > cap) {
      out_fs = std::copysign(cap, trial);
      sliding = true;
    }
    fs = out_fs;
    double slip_work = 0.0;
    if (ks > 0.0) {
      slip_work = -0.5 * (fs_old + out_fs) * du_s - (out_fs * out_fs - fs_old * fs_old) / (2.0 * ks);
    }
    // Dashpot push along n (positive = apart) opposes the separation velocity vn; the work it
    // does on the bodies is push * vn dt, so its dissipation is minus that.
    const double fdn_new = -cn * vn;
    const double fds_new = sliding ? 0.0 : -cs * vs;  // PFC: shear dashpot off while sliding
    const double viscous_work = -0.5 * (fdn + fdn_new) * vn * dt - 0.5 * (fds + fds_new) * du_s;
    fdn = fdn_new;
    fds = fds_new;
    return {fn_el + fdn_new, out_fs + fds_new, slip_work, viscous_work};
  }
};

// Dashpot coefficient c = 2 zeta sqrt(m* k) for a critical damping ratio zeta.
inline double dashpot(double zeta, double k, double reduced_mass) {
  return zeta > 0.0 ? 2.0 * zeta * std::sqrt(k * reduced_mass) : 0.0;
}

}  // namespace ts::dem
