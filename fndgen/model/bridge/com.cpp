#include "bridge.hpp"

#include <pinocchio/algorithm/center-of-mass.hpp>

namespace fndgen_bridge
{
  casadi::Function make_com(const ADModel & model)
  {
    ADData data(model);
    SX q = SX::sym("q", model.nq);
    pinocchio::centerOfMass(model, data, to_eigen(q), false);
    return casadi::Function("com", {q}, {to_casadi(data.com[0])}, {"q"}, {"com"});
  }
} // namespace fndgen_bridge
