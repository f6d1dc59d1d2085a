// Materials and the contact parameters that follow from two bodies' properties. The contact
// coefficients (kn, ks, friction, damping ratios, rolling friction, ...) are the fields the
// registered sub-models of contact_law.hpp declare; each declares how two materials (and a
// wall and a disc) mix (ContactLaw::mix).
#pragma once

#include <string>
#include <vector>

#include "dem/contact_law.hpp"

namespace ts::dem {

struct Material : ContactLaw::MaterialCoefficients {
  std::string name;
  double density = 2700.0;  // kg/m^3 (discs are 1 m thick: mass = density * pi r^2)
};

// One contact's mixed parameters (per material pair, per wall and material).
using ContactParams = ContactLaw::Params;

}  // namespace ts::dem
