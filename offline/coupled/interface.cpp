#include "coupled/interface.hpp"

#include <algorithm>
#include "common/progress.hpp"
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "common/input.hpp"

namespace ts::coupled {

namespace {
class CouplingFix final : public dem::Fix {
 public:
  CouplingFix(Interface& i, std::string name) : i_(i), name_(std::move(name)) {}
  std::string name() const override { return name_; }
  void before_step(dem::World&) override { i_.before_dem_step(); }

 private:
  Interface& i_;
  std::string name_;
};
}  // namespace

Interface::Interface(dem::World& world, fem::Model& fe, double kn, double ks, double friction)
    : w_(world), m_(fe), nodes_(fe.mesh().top) {
  std::int64_t next_id = 1;
  std::int32_t surface = 1;
  for (const dem::Wall& wl : world.walls) {
    next_id = std::max(next_id, wl.id + 1);
    surface = std::max(surface, wl.surface + 1);
  }
  for (std::size_t k = 0; k + 1 < nodes_.size(); ++k) {
    dem::Wall wall;
    wall.id = next_id++;
    // One surface: a grain touches the FE surface once, at its closest segment (dem::Wall::surface).
    wall.surface = surface;
    wall.p1 = {fe.x(nodes_[k]), fe.y(nodes_[k])};
    wall.p2 = {fe.x(nodes_[k + 1]), fe.y(nodes_[k + 1])};
    wall.kn = kn;
    wall.ks = ks;
    wall.friction = friction;
    walls_.push_back(world.walls.size());
    world.walls.push_back(wall);
  }
  x_old_.resize(nodes_.size());
  y_old_.resize(nodes_.size());
  fx_node_.resize(nodes_.size());
  fy_node_.resize(nodes_.size());
  // Contact stiffness the nodes feel, for the FE stable step (two walls share a node).
  for (int nd : nodes_) fe.add_stiffness(nd, 2.0 * std::max(kn, ks));
  for (std::size_t k : walls_) wall_ids_.push_back(world.walls[k].id);
  fix_name_ = "fe-interface-" + std::to_string(wall_ids_.empty() ? 0 : wall_ids_.front());
  world.add_fix(std::make_shared<CouplingFix>(*this, fix_name_));
}

Interface::~Interface() { w_.remove_fix(fix_name_); }

void Interface::check_walls() const {
  for (std::size_t k = 0; k < walls_.size(); ++k) {
    if (walls_[k] >= w_.walls.size() || w_.walls[walls_[k]].id != wall_ids_[k])
      throw std::logic_error("coupled: interface wall " + std::to_string(wall_ids_[k]) +
                             " moved in the world's wall list (walls are referred to by id)");
  }
}

double Interface::work_on_discs() const {
  check_walls();
  double W = 0.0;
  for (std::size_t k : walls_) W += w_.walls[k].work;
  return W;
}

void Interface::set_subcycles(int n) {
  if (n < 1) throw std::invalid_argument("coupled: subcycles must be >= 1");
  subcycles_ = n;
}

void Interface::step(double dt, double fe_damping) {
  set_step(dt, fe_damping);
  w_.step();
}

void Interface::before_dem_step() {
  const io::ScopedTimer timer(seconds_);
  // The walls advance by v dt in the DEM step: with another dt (World lowers an automatic step
  // at rebuilds) they would drift off the FE nodes.
  const double dt = dt_;
  if (w_.dt() != dt) {
    throw std::logic_error("coupled step: the DEM step " + io::format_number(w_.dt()) + " s differs from the coupled step " +
                           io::format_number(dt) + " s; give the world settings.dt = the coupled step");
  }
  check_walls();
  const double fe_damping = fe_damping_;
  fy_ = wall_fy_ = 0.0;
  std::fill(fx_node_.begin(), fx_node_.end(), 0.0);
  std::fill(fy_node_.begin(), fy_node_.end(), 0.0);
  for (std::size_t k = 0; k < walls_.size(); ++k) {
    const dem::Wall& wl = w_.walls[walls_[k]];
    wall_fy_ += wl.force.y;
    m_.add_force(nodes_[k], wl.force_p1.x, wl.force_p1.y);
    m_.add_force(nodes_[k + 1], wl.force_p2.x, wl.force_p2.y);
    fx_node_[k] += wl.force_p1.x;
    fy_node_[k] += wl.force_p1.y;
    fx_node_[k + 1] += wl.force_p2.x;
    fy_node_[k + 1] += wl.force_p2.y;
    fy_ += wl.force_p1.y + wl.force_p2.y;
  }
  // Work the nodes receive in each FE (sub)step: their handed-over force along their motion.
  auto node_work = [&](const std::vector<double>& xa, const std::vector<double>& ya) {
    double W = 0.0;
    for (std::size_t i = 0; i < nodes_.size(); ++i) W += fx_node_[i] * (m_.x(nodes_[i]) - xa[i]) + fy_node_[i] * (m_.y(nodes_[i]) - ya[i]);
    return W;
  };
  // The same forces along the walls' end-point displacements over the DEM step (v dt, set below).
  auto wall_work = [&] {
    double W = 0.0;
    for (std::size_t k = 0; k < walls_.size(); ++k) {
      const dem::Wall& wl = w_.walls[walls_[k]];
      W += dt * (wl.force_p1.x * wl.v1.x + wl.force_p1.y * wl.v1.y + wl.force_p2.x * wl.v2.x + wl.force_p2.y * wl.v2.y);
    }
    return W;
  };
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    x_old_[i] = m_.x(nodes_[i]);
    y_old_[i] = m_.y(nodes_[i]);
  }
  if (subcycles_ > 1) {
    const double h = dt / subcycles_;
    std::vector<double>& xs = sub_x_;
    std::vector<double>& ys = sub_y_;
    xs = x_old_;
    ys = y_old_;
    m_.step(h, fe_damping);
    work_nodes_ += node_work(xs, ys);
    for (int s = 1; s < subcycles_; ++s) {
      for (std::size_t i = 0; i < nodes_.size(); ++i) {
        xs[i] = m_.x(nodes_[i]);
        ys[i] = m_.y(nodes_[i]);
        m_.add_force(nodes_[i], fx_node_[i], fy_node_[i]);
      }
      m_.step(h, fe_damping);
      work_nodes_ += node_work(xs, ys);
    }
    for (std::size_t k = 0; k < walls_.size(); ++k) {
      const int a = nodes_[k], b = nodes_[k + 1];
      w_.set_wall_nodes(walls_[k], {x_old_[k], y_old_[k]}, {x_old_[k + 1], y_old_[k + 1]},
                        {(m_.x(a) - x_old_[k]) / dt, (m_.y(a) - y_old_[k]) / dt},
                        {(m_.x(b) - x_old_[k + 1]) / dt, (m_.y(b) - y_old_[k + 1]) / dt});
    }
    work_walls_ += wall_work();
    return;
  }
  m_.step(dt, fe_damping);
  work_nodes_ += node_work(x_old_, y_old_);
  for (std::size_t k = 0; k < walls_.size(); ++k) {
    const int a = nodes_[k], b = nodes_[k + 1];
    w_.set_wall_nodes(walls_[k], {x_old_[k], y_old_[k]}, {x_old_[k + 1], y_old_[k + 1]},
                      {m_.vx()[static_cast<std::size_t>(a)], m_.vy()[static_cast<std::size_t>(a)]},
                      {m_.vx()[static_cast<std::size_t>(b)], m_.vy()[static_cast<std::size_t>(b)]});
  }
  work_walls_ += wall_work();
}


}  // namespace ts::coupled
