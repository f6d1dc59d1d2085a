#include "dem/discs.hpp"

namespace ts::dem {
namespace {

template <class T>
void apply(std::vector<T>& v, const std::vector<std::int32_t>& order, std::vector<T>& scratch) {
  scratch.resize(v.size());
  for (std::size_t k = 0; k < order.size(); ++k) scratch[k] = v[static_cast<std::size_t>(order[k])];
  v.swap(scratch);
}

}  // namespace

void Discs::permute(const std::vector<std::int32_t>& order) {
  std::vector<double> d;
  for (auto* a : {&x, &y, &vx, &vy, &omega, &theta, &fx, &fy, &moment, &radius, &mass, &inertia,
                  &inv_mass, &inv_inertia, &x_build, &y_build, &skin_extra, &ext_fx, &ext_fy, &ext_m}) {
    apply(*a, order, d);
  }
  std::vector<std::int32_t> i32;
  apply(material, order, i32);
  apply(tag, order, i32);
  apply(clump, order, i32);
  std::vector<std::uint8_t> u8;
  apply(fixed, order, u8);
  apply(prescribed, order, u8);
  std::vector<std::int64_t> i64;
  apply(id, order, i64);
  apply(grain, order, i64);
}

}  // namespace ts::dem
