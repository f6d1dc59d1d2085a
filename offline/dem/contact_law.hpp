// The contact law in use: one sub-model per slot of contact_model.hpp (normal, tangential,
// damping, rolling). Material and Wall carry the coefficients every registered sub-model
// declares, the scene reader reads them by their declared keys, and the pair and wall kernels,
// the energy ledger, contacts() and the step estimate all call these sub-models. To add a law:
// write its file (see README "How to add a contact law") and name it here; an optional slot
// left empty is NoSubModel<...>.
#pragma once

#include "dem/contact_linear.hpp"
#include "dem/contact_model.hpp"
#include "dem/contact_rolling.hpp"

namespace ts::dem {

using ContactLaw = GranularModel<HookeNormal, CoulombTangential, ViscousDamping, RollingLaw>;

}  // namespace ts::dem
