#include "fem/model.hpp"

#include "common/checkpoint.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ts::fem {
namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kXi[4] = {-1.0, 1.0, 1.0, -1.0}, kEta[4] = {-1.0, -1.0, 1.0, 1.0};
constexpr double kG = 0.57735026918962576451;  // 1/sqrt(3)
constexpr double kGx[4] = {-kG, kG, kG, -kG}, kGy[4] = {-kG, -kG, kG, kG};

std::vector<double> graded(double length, int n, double last_over_first) {
  std::vector<double> c(static_cast<std::size_t>(n) + 1, 0.0);
  const double r = n > 1 ? std::pow(last_over_first, 1.0 / (n - 1)) : 1.0;
  double sum = 0.0, h = 1.0;
  for (int k = 0; k < n; ++k, h *= r) sum += h;
  h = length / sum;
  for (int k = 0; k < n; ++k, h *= r) c[static_cast<std::size_t>(k) + 1] = c[static_cast<std::size_t>(k)] + h;
  c.back() = length;
  return c;
}
}  // namespace

Mesh rectangle(double width, double height, int nx, int ny, double grading, double x_grading) {
  if (!(width > 0.0) || !(height > 0.0) || nx < 1 || ny < 1 || !(grading > 0.0) || !(x_grading > 0.0))
    throw std::invalid_argument("mesh: need width, height > 0, nx, ny >= 1, grading > 0");
  Mesh m;
  m.nx = nx;
  m.ny = ny;
  m.width = width;
  m.height = height;
  const std::vector<double> ys = graded(height, ny, grading);
  // Columns shrink toward x = 0: first (leftmost) / last = x_grading, i.e. last/first = 1/x_grading.
  const std::vector<double> xs = graded(width, nx, 1.0 / x_grading);
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      m.x.push_back(xs[static_cast<std::size_t>(i)]);
      m.y.push_back(ys[static_cast<std::size_t>(j)]);
    }
  auto id = [&](int i, int j) { return j * (nx + 1) + i; };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) m.elements.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
  for (int i = 0; i <= nx; ++i) {
    m.bottom.push_back(id(i, 0));
    m.top.push_back(id(i, ny));
  }
  for (int j = 0; j <= ny; ++j) {
    m.left.push_back(id(0, j));
    m.right.push_back(id(nx, j));
  }
  return m;
}

io::TimeFunction Load::function() const {
  switch (time) {
    case Time::Constant: return io::TimeFunction::constant();
    case Time::Ramp: return io::TimeFunction::ramp(ramp_time);
    case Time::Haversine: return io::TimeFunction::haversine(frequency_hz, cycles);
    case Time::Pulse: return io::TimeFunction::pulse(pulse_duration);
    case Time::Table: return io::TimeFunction::tabulated(table_t, table_f);
  }
  return io::TimeFunction::constant();
}

// value x factor(t) = min_value + (value - min_value) f(t).
double Load::factor(double t) const {
  if (time == Time::Table) return value != 0.0 ? (min_value + (value - min_value) * io::interpolate(table_t, table_f, t)) / value : 0.0;
  const double f = function().at(t);
  return value != 0.0 ? (min_value + (value - min_value) * f) / value : 0.0;
}
double Load::magnitude(double t) const { return value * factor(t); }

Model::Model(Mesh mesh, Material material) : mesh_(std::move(mesh)), mat_(material) {
  const std::string err = mat_.check();
  if (!err.empty()) throw std::invalid_argument("material: " + err);
  k_ = constants(mat_);
  build();
}

void Model::build() {
  const std::size_t n = mesh_.x.size();
  x0_ = mesh_.x;
  y0_ = mesh_.y;
  for (auto* v : {&ux_, &uy_, &vx_, &vy_, &mass_, &fx_, &fy_, &fx_ext_, &fy_ext_, &k_extra_, &k_node_, &cx_, &cy_, &rx_, &ry_,
                  &dux_, &duy_, &px_, &py_})
    v->assign(n, 0.0);
  fix_.assign(n, 0);
  geom_.resize(mesh_.elements.size());
  gp_.assign(4 * mesh_.elements.size(), StressPoint{});
  plastic_work_.assign(mesh_.elements.size(), 0.0);
  std::vector<double> lmin(n, std::numeric_limits<double>::infinity());
  for (std::size_t e = 0; e < mesh_.elements.size(); ++e) {
    const auto& nd = mesh_.elements[e];
    ElemGeom& g = geom_[e];
    g.area = 0.0;
    for (int q = 0; q < 4; ++q) {
      double dxi[4], deta[4];
      for (int a = 0; a < 4; ++a) {
        dxi[a] = 0.25 * kXi[a] * (1.0 + kEta[a] * kGy[q]);
        deta[a] = 0.25 * kEta[a] * (1.0 + kXi[a] * kGx[q]);
      }
      double j11 = 0, j12 = 0, j21 = 0, j22 = 0;
      for (int a = 0; a < 4; ++a) {
        j11 += dxi[a] * x0_[nd[a]];
        j12 += dxi[a] * y0_[nd[a]];
        j21 += deta[a] * x0_[nd[a]];
        j22 += deta[a] * y0_[nd[a]];
      }
      const double det = j11 * j22 - j12 * j21;
      if (!(det > 0.0)) throw std::invalid_argument("mesh: element " + std::to_string(e) + " is inverted or degenerate");
      for (int a = 0; a < 4; ++a) {
        g.bx[q][a] = (j22 * dxi[a] - j12 * deta[a]) / det;
        g.by[q][a] = (-j21 * dxi[a] + j11 * deta[a]) / det;
      }
      g.w[q] = det;
      g.area += det;
      for (int a = 0; a < 4; ++a) mass_[nd[a]] += mat_.density * det * 0.25 * (1.0 + kXi[a] * kGx[q]) * (1.0 + kEta[a] * kGy[q]);
    }
    g.bbx = g.bby = {0.0, 0.0, 0.0, 0.0};
    for (int q = 0; q < 4; ++q)
      for (int a = 0; a < 4; ++a) {
        g.bbx[a] += g.w[q] * g.bx[q][a] / g.area;
        g.bby[a] += g.w[q] * g.by[q][a] / g.area;
      }
    const double d1 = std::hypot(x0_[nd[2]] - x0_[nd[0]], y0_[nd[2]] - y0_[nd[0]]);
    const double d2 = std::hypot(x0_[nd[3]] - x0_[nd[1]], y0_[nd[3]] - y0_[nd[1]]);
    g.length = g.area / std::max(d1, d2);
    for (int a = 0; a < 4; ++a) lmin[nd[a]] = std::min(lmin[nd[a]], g.length);
  }
  for (std::size_t i = 0; i < n; ++i) k_node_[i] = 4.0 * mass_[i] * std::pow(mat_.vp() / lmin[i], 2);
  // Greedy colouring: an element takes the first colour none of its nodes has yet.
  std::vector<std::uint32_t> node_colours(n, 0);  // bit c set: node touched by colour c
  for (std::size_t e = 0; e < mesh_.elements.size(); ++e) {
    std::uint32_t used = 0;
    for (int nd : mesh_.elements[e]) used |= node_colours[nd];
    int c = 0;
    while (used & (1u << c)) ++c;
    if (c >= 32) throw std::invalid_argument("mesh: a node is shared by too many elements");
    if (static_cast<std::size_t>(c) >= colours_.size()) colours_.resize(static_cast<std::size_t>(c) + 1);
    colours_[static_cast<std::size_t>(c)].push_back(static_cast<std::uint32_t>(e));
    for (int nd : mesh_.elements[e]) node_colours[nd] |= 1u << c;
  }
}

void Model::set_edges(EdgeBc left, EdgeBc right, EdgeBc bottom, EdgeBc top) {
  edge_ = {left, right, bottom, top};
  apply_edges(true);
}

void Model::apply_edges(bool static_stage) {
  std::fill(fix_.begin(), fix_.end(), 0);
  const std::array<const std::vector<int>*, 4> sets = {&mesh_.left, &mesh_.right, &mesh_.bottom, &mesh_.top};
  for (int k = 0; k < 4; ++k) {
    const bool vertical = k < 2;  // left/right: normal is x
    for (int nd : *sets[static_cast<std::size_t>(k)]) {
      std::uint8_t f = 0;
      switch (edge_[static_cast<std::size_t>(k)]) {
        case EdgeBc::Free: break;
        case EdgeBc::Roller: f = vertical ? 1 : 2; break;
        case EdgeBc::Fixed: f = 3; break;
        case EdgeBc::Viscous: f = static_stage ? 3 : 0; break;
        case EdgeBc::RollerViscous: f = vertical ? 1 : 2; break;
      }
      fix_[nd] |= f;
    }
  }
}

void Model::add_load(const Load& l) {
  if (!(l.x1 > l.x0)) throw std::invalid_argument("load: need x1 > x0");
  using E = Load::Edge;
  const std::vector<int>& edge = l.edge == E::Top ? mesh_.top : l.edge == E::Bottom ? mesh_.bottom
                               : l.edge == E::Left ? mesh_.left : mesh_.right;
  const std::vector<double>& coord = l.edge == E::Top || l.edge == E::Bottom ? x0_ : y0_;
  const std::array<double, 2> inward = l.edge == E::Top ? std::array<double, 2>{0.0, -1.0}
                                     : l.edge == E::Bottom ? std::array<double, 2>{0.0, 1.0}
                                     : l.edge == E::Left ? std::array<double, 2>{1.0, 0.0}
                                                         : std::array<double, 2>{-1.0, 0.0};
  std::vector<int> nodes;
  std::vector<double> share;
  for (std::size_t i = 0; i < edge.size(); ++i) {
    double s = 0.0;
    // Consistent share of a unit pressure over the overlap of [x0, x1] with each adjacent edge
    // segment: the integral of the linear shape function of this node over the overlap.
    for (int side = -1; side <= 1; side += 2) {
      const std::size_t j = side < 0 ? i - 1 : i + 1;
      if ((side < 0 && i == 0) || j >= edge.size()) continue;
      const double xa = coord[edge[i]], xb = coord[edge[j]];
      const double lo = std::max(std::min(xa, xb), l.x0), hi = std::min(std::max(xa, xb), l.x1);
      if (!(hi > lo)) continue;
      auto N = [&](double xx) { return (xx - xb) / (xa - xb); };  // 1 at this node, 0 at the other
      s += 0.5 * (N(lo) + N(hi)) * (hi - lo);
    }
    const double xi = coord[edge[i]];
    const bool inside = xi >= l.x0 - 1e-12 && xi <= l.x1 + 1e-12;
    if (l.type == Load::Type::Pressure ? s > 0.0 : inside) {
      nodes.push_back(edge[i]);
      share.push_back(s);
    }
  }
  if (nodes.empty()) throw std::invalid_argument("load: the interval holds no node of its edge");
  // The width the load acts on. Pressure: x1 - x0. Velocity: the driven nodes' tributary width,
  // half of each edge segment beside a driven node (a segment between two driven nodes counts
  // whole), which is x1 - x0 when nodes lie at x0 and x1 and narrower when they do not.
  double width = l.x1 - l.x0;
  if (l.type == Load::Type::Velocity) {
    width = 0.0;
    for (std::size_t i = 0; i + 1 < edge.size(); ++i) {
      const bool a = std::find(nodes.begin(), nodes.end(), edge[i]) != nodes.end();
      const bool b = std::find(nodes.begin(), nodes.end(), edge[i + 1]) != nodes.end();
      width += 0.5 * ((a ? 1.0 : 0.0) + (b ? 1.0 : 0.0)) * std::fabs(coord[edge[i + 1]] - coord[edge[i]]);
    }
  }
  load_width_.push_back(width);
  loads_.push_back(l);
  load_nodes_.push_back(nodes);
  load_share_.push_back(share);
  load_normal_.push_back(inward);
  reaction_.push_back(0.0);
}

double Model::stable_dt(double safety) const {
  double dt = std::numeric_limits<double>::infinity();
  for (const ElemGeom& g : geom_) dt = std::min(dt, g.length / mat_.vp());
  for (std::size_t i = 0; i < mass_.size(); ++i)
    if (k_extra_[i] > 0.0) dt = std::min(dt, 2.0 * std::sqrt(mass_[i] / (k_node_[i] + k_extra_[i])));
  return safety * dt;
}

void Model::set_initial_stress(const std::array<double, 4>& s) {
  for (StressPoint& p : gp_) p.s = s;
  compute_internal(dux_, duy_, false);  // forces from the stresses; no increment read
}

// Soil forces on the nodes (-sum B-bar^T sigma w) into fx_, fy_; with update, the stresses are
// first advanced by the strain of the displacement increment (dux, duy).
void Model::compute_internal(const std::vector<double>& dux, const std::vector<double>& duy, bool update) {
  std::fill(fx_.begin(), fx_.end(), 0.0);
  std::fill(fy_.begin(), fy_.end(), 0.0);
  const int team = threads_ > 0 ? threads_ : omp_get_max_threads();
  const bool parallel = geom_.size() >= 512 && team > 1;
  // By colour groups (each element's nodes written by one thread of a group), so every node sums
  // in the same order on any thread count. Serial: no parallel region (libgomp's barriers make a
  // futex call per group even in a team of one).
  if (!parallel) {
    for (const std::vector<std::uint32_t>& group : colours_)
      for (std::uint32_t e : group) element_internal(e, dux, duy, update);
    return;
  }
#pragma omp parallel num_threads(team)
  for (const std::vector<std::uint32_t>& group : colours_) {
#pragma omp for schedule(static)
  for (std::size_t gi = 0; gi < group.size(); ++gi) element_internal(group[gi], dux, duy, update);
  }  // the implicit barrier of each group's loop separates the groups
}

void Model::element_internal(std::size_t e, const std::vector<double>& dux, const std::vector<double>& duy, bool update) {
  const auto& nd = mesh_.elements[e];
  const ElemGeom& g = geom_[e];
  const auto& bbx = g.bbx;
  const auto& bby = g.bby;
  double ux[4], uy[4];
  if (update) {
    for (int a = 0; a < 4; ++a) {
      ux[a] = dux[nd[a]];
      uy[a] = duy[nd[a]];
    }
  }
  double evbar = 0.0;
  if (update)
    for (int a = 0; a < 4; ++a) evbar += bbx[a] * ux[a] + bby[a] * uy[a];
  double f[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  for (int q = 0; q < 4; ++q) {
    StressPoint& p = gp_[4 * e + static_cast<std::size_t>(q)];
    if (update) {
      double ex = 0, ey = 0, gxy = 0;
      for (int a = 0; a < 4; ++a) {
        ex += g.bx[q][a] * ux[a];
        ey += g.by[q][a] * uy[a];
        gxy += g.by[q][a] * ux[a] + g.bx[q][a] * uy[a];
      }
      const double corr = 0.5 * (evbar - (ex + ey));  // mean dilatation over the element
      const std::array<double, 4> ep0 = p.ep;
      if (update_stress(k_, p, ex + corr, ey + corr, gxy)) {
        // Plastic work of the return: sigma_new : d(eps_p) (ep holds the xy tensor component).
        plastic_work_[e] += g.w[q] * (p.s[0] * (p.ep[0] - ep0[0]) + p.s[1] * (p.ep[1] - ep0[1]) +
                                      2.0 * p.s[2] * (p.ep[2] - ep0[2]) + p.s[3] * (p.ep[3] - ep0[3]));
      }
    }
    const double sxx = p.s[0], syy = p.s[1], sxy = p.s[2], w = g.w[q];
    for (int a = 0; a < 4; ++a) {
      const double dx = g.bx[q][a] - bbx[a], dy = g.by[q][a] - bby[a];
      f[2 * a] -= w * (g.bx[q][a] * sxx + g.by[q][a] * sxy - 0.5 * dx * (sxx + syy));
      f[2 * a + 1] -= w * (g.by[q][a] * syy + g.bx[q][a] * sxy - 0.5 * dy * (sxx + syy));
    }
  }
  for (int a = 0; a < 4; ++a) {
    fx_[nd[a]] += f[2 * a];
    fy_[nd[a]] += f[2 * a + 1];
  }
}

void Model::strain_from_displacement(const std::vector<double>& dux, const std::vector<double>& duy) {
  for (std::size_t i = 0; i < ux_.size(); ++i) {
    ux_[i] += dux[i];
    uy_[i] += duy[i];
  }
  compute_internal(dux, duy, true);
}

void Model::activate_dashpots() {
  if (dashpots_) return;
  // Reactions on viscous edges: what the constraints held (soil + gravity + external), kept as
  // constant forces once the constraint is replaced by dashpots.
  const std::array<const std::vector<int>*, 4> sets = {&mesh_.left, &mesh_.right, &mesh_.bottom, &mesh_.top};
  std::vector<std::uint8_t> viscous(nodes(), 0);
  for (int k = 0; k < 4; ++k) {
    const EdgeBc bc = edge_[static_cast<std::size_t>(k)];
    const auto& s = *sets[static_cast<std::size_t>(k)];
    const bool vertical = k < 2;
    const double rho = mat_.density;
    if (bc == EdgeBc::RollerViscous) {
      // Tangential (shear) dashpot only; a roller carries no tangential reaction to hold.
      for (std::size_t i = 0; i + 1 < s.size(); ++i) {
        const double L = std::hypot(x0_[s[i + 1]] - x0_[s[i]], y0_[s[i + 1]] - y0_[s[i]]);
        for (int nd : {s[i], s[i + 1]}) (vertical ? cy_ : cx_)[nd] += rho * mat_.vs() * 0.5 * L;
      }
      continue;
    }
    if (bc != EdgeBc::Viscous) continue;
    for (std::size_t i = 0; i + 1 < s.size(); ++i) {
      const double L = std::hypot(x0_[s[i + 1]] - x0_[s[i]], y0_[s[i + 1]] - y0_[s[i]]);
      for (int nd : {s[i], s[i + 1]}) {
        (vertical ? cx_ : cy_)[nd] += rho * mat_.vp() * 0.5 * L;  // normal
        (vertical ? cy_ : cx_)[nd] += rho * mat_.vs() * 0.5 * L;  // shear
        viscous[nd] = 1;
      }
    }
  }
  for (std::size_t i = 0; i < nodes(); ++i) {
    if (!viscous[i]) continue;
    rx_[i] = -(fx_[i] + mass_[i] * gravity_[0]);
    ry_[i] = -(fy_[i] + mass_[i] * gravity_[1]);
  }
  apply_edges(false);
  // Nodes also on a roller/fixed edge keep that constraint.
  dashpots_ = true;
}

void Model::step(double dt, double alpha) {
  const double t = time_;
  // Pressure loads at the middle of the step, into px_, py_ (kept for the static check).
  for (std::size_t k = 0; k < loads_.size(); ++k)
    for (int nd : load_nodes_[k]) px_[nd] = py_[nd] = 0.0;
  for (std::size_t k = 0; k < loads_.size(); ++k) {
    const Load& l = loads_[k];
    if (l.type != Load::Type::Pressure) continue;
    const double v = l.magnitude(t + 0.5 * dt);
    const auto& nrm = load_normal_[k];
    for (std::size_t i = 0; i < load_nodes_[k].size(); ++i) {
      px_[load_nodes_[k][i]] += v * load_share_[k][i] * nrm[0];
      py_[load_nodes_[k][i]] += v * load_share_[k][i] * nrm[1];
    }
  }
  // Reactions of velocity loads: the soil force on the prescribed nodes before the update.
  for (std::size_t k = 0; k < loads_.size(); ++k) {
    if (loads_[k].type != Load::Type::Velocity) continue;
    double r = 0.0;
    const auto& nrm = load_normal_[k];
    for (int nd : load_nodes_[k]) r -= (fx_[nd] + mass_[nd] * gravity_[0]) * nrm[0] + (fy_[nd] + mass_[nd] * gravity_[1]) * nrm[1];
    reaction_[k] = r;
  }
  const std::size_t n = nodes();
  for (std::size_t i = 0; i < n; ++i) {
    double f[2] = {fx_[i] + fx_ext_[i] + px_[i] + rx_[i] + mass_[i] * gravity_[0],
                   fy_[i] + fy_ext_[i] + py_[i] + ry_[i] + mass_[i] * gravity_[1]};
    double* v[2] = {&vx_[i], &vy_[i]};
    const double c[2] = {cx_[i], cy_[i]};
    const double ext[2] = {fx_ext_[i] + px_[i], fy_ext_[i] + py_[i]}, react[2] = {rx_[i], ry_[i]};
    for (int d = 0; d < 2; ++d) {
      if (fix_[i] & (1u << d)) {
        *v[d] = 0.0;
        continue;
      }
      const double v_old = *v[d];
      double damp = 0.0;
      if (alpha > 0.0 && *v[d] != 0.0) {
        damp = -alpha * std::fabs(f[d]) * (*v[d] > 0.0 ? 1.0 : -1.0);
        f[d] += damp;
      }
      const double m = mass_[i];
      *v[d] = ((m - 0.5 * dt * c[d]) * *v[d] + dt * f[d]) / (m + 0.5 * dt * c[d]);
      // Works over the step, F^n . dt v_mid (EnergyLedger); the soil's is not booked: the strain
      // and plastic terms stand for it.
      const double du = dt * 0.5 * (v_old + *v[d]);
      ledger_.gravity_work += mass_[i] * gravity_[static_cast<std::size_t>(d)] * du;
      ledger_.external_work += ext[d] * du;
      ledger_.reaction_work += react[d] * du;
      ledger_.local_damping -= damp * du;
      ledger_.dashpot += c[d] * 0.5 * (v_old + *v[d]) * du;
    }
    fx_ext_[i] = fy_ext_[i] = 0.0;
  }
  for (std::size_t k = 0; k < loads_.size(); ++k) {
    const Load& l = loads_[k];
    if (l.type != Load::Type::Velocity) continue;
    const double v = l.magnitude(t + 0.5 * dt);
    const auto& nrm = load_normal_[k];
    for (int nd : load_nodes_[k]) (nrm[0] != 0.0 ? vx_[nd] : vy_[nd]) = v * (nrm[0] != 0.0 ? nrm[0] : nrm[1]);
  }
  for (std::size_t i = 0; i < n; ++i) {
    dux_[i] = dt * vx_[i];
    duy_[i] = dt * vy_[i];
    ux_[i] += dux_[i];
    uy_[i] += duy_[i];
  }
  compute_internal(dux_, duy_, true);
  time_ += dt;
  ++steps_;
}

bool Model::static_step(std::int64_t k, double alpha, double ratio, double dt) {
  step(dt, alpha);
  if ((k & 31) != 31) return false;
  // Unbalanced force of each free node component: soil + gravity + held reaction + pressure.
  double ext = 0.0;
  for (std::size_t l = 0; l < loads_.size(); ++l)
    for (int nd : load_nodes_[l]) ext += std::hypot(px_[nd], py_[nd]);
  double unbal = 0.0, scale = 0.0;
  for (std::size_t i = 0; i < nodes(); ++i) {
    const double gx = mass_[i] * gravity_[0], gy = mass_[i] * gravity_[1];
    double fx = fx_[i] + gx + rx_[i] + px_[i], fy = fy_[i] + gy + ry_[i] + py_[i];
    if (fix_[i] & 1u) fx = 0.0;
    if (fix_[i] & 2u) fy = 0.0;
    unbal = std::max(unbal, std::hypot(fx, fy));
    scale += std::hypot(gx, gy) + std::hypot(fx_[i], fy_[i]);
  }
  scale = (scale + ext) / static_cast<double>(nodes());
  static_ratio_ = scale > 0.0 ? unbal / scale : 0.0;
  return scale > 0.0 && unbal / scale < ratio;
}

void Model::finish_static() {
  std::fill(vx_.begin(), vx_.end(), 0.0);
  std::fill(vy_.begin(), vy_.end(), 0.0);
  activate_dashpots();
}

std::int64_t Model::solve_static(double alpha, double ratio, std::int64_t max_steps, double dt) {
  std::int64_t k = 0;
  while (k < max_steps)
    if (static_step(k++, alpha, ratio, dt)) break;
  finish_static();
  return k;
}

EnergyLedger Model::energy() const {
  EnergyLedger e = ledger_;
  e.kinetic = 0.0;
  for (std::size_t i = 0; i < nodes(); ++i) e.kinetic += 0.5 * mass_[i] * (vx_[i] * vx_[i] + vy_[i] * vy_[i]);
  // Elastic strain energy density, plane strain with sigma_zz: 1/(2E) [sxx^2 + syy^2 + szz^2 -
  // 2 nu (sxx syy + syy szz + szz sxx)] + sxy^2 / (2G).
  const double E = mat_.E, nu = mat_.nu, G = mat_.shear();
  e.strain = 0.0;
  for (std::size_t k = 0; k < gp_.size(); ++k) {
    const auto& s = gp_[k].s;
    const double w = geom_[k / 4].w[k % 4];
    e.strain += w * ((s[0] * s[0] + s[1] * s[1] + s[3] * s[3] - 2.0 * nu * (s[0] * s[1] + s[1] * s[3] + s[3] * s[0])) / (2.0 * E) +
                     s[2] * s[2] / (2.0 * G));
  }
  e.plastic = 0.0;
  for (double w : plastic_work_) e.plastic += w;
  return e;
}

void Model::reset_energy() {
  ledger_ = EnergyLedger{};
  std::fill(plastic_work_.begin(), plastic_work_.end(), 0.0);
  const EnergyLedger now = energy();
  ledger_.initial = now.kinetic + now.strain;
}

std::array<double, 4> Model::element_stress(std::size_t e) const {
  std::array<double, 4> s{};
  for (int q = 0; q < 4; ++q)
    for (int c = 0; c < 4; ++c) s[static_cast<std::size_t>(c)] += 0.25 * gp_[4 * e + static_cast<std::size_t>(q)].s[static_cast<std::size_t>(c)];
  return s;
}
std::array<double, 4> Model::element_plastic_strain(std::size_t e) const {
  std::array<double, 4> s{};
  for (int q = 0; q < 4; ++q)
    for (int c = 0; c < 4; ++c) s[static_cast<std::size_t>(c)] += 0.25 * gp_[4 * e + static_cast<std::size_t>(q)].ep[static_cast<std::size_t>(c)];
  return s;
}
double Model::element_equivalent_plastic_strain(std::size_t e) const {
  double s = 0.0;
  for (int q = 0; q < 4; ++q) s += 0.25 * gp_[4 * e + static_cast<std::size_t>(q)].ep_eq;
  return s;
}

double Model::load_force(std::size_t k) const {
  const Load& l = loads_[k];
  if (l.type == Load::Type::Velocity) return reaction_[k];
  double s = 0.0;
  for (double x : load_share_[k]) s += x;
  return l.magnitude(time_) * s;
}

double Model::load_settlement(std::size_t k) const {
  double s = 0.0;
  const auto& nrm = load_normal_[k];
  for (int nd : load_nodes_[k]) s += ux_[nd] * nrm[0] + uy_[nd] * nrm[1];
  return s / static_cast<double>(load_nodes_[k].size());
}

template <class Self, class IO>
void Model::state_io(Self& m, IO& io) {
  for (auto* v : {&m.ux_, &m.uy_, &m.vx_, &m.vy_, &m.cx_, &m.cy_, &m.rx_, &m.ry_}) io.same(*v, "node");
  io.same(m.reaction_, "load");
  io.same(m.fix_, "node");
  io.same(m.gp_, "element");
  io.pod(m.time_);
  io.pod(m.steps_);
  io.pod(m.dashpots_);
  io.pod(m.ledger_);
  io.same(m.plastic_work_, "element");
}

void Model::save(std::ostream& o) const {
  io::BinaryWriter w{o};
  state_io(*this, w);
  if (!o) throw std::runtime_error("checkpoint: write failed");
}

void Model::load(std::istream& in) {
  io::BinaryReader r{in};
  state_io(*this, r);
  compute_internal(dux_, duy_, false);  // the soil forces follow from the stresses
}

}  // namespace ts::fem
