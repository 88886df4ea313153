#include "bridge.hpp"

#include <pinocchio/algorithm/rnea.hpp>

namespace fndgen_bridge
{
  casadi::Function make_gravity(const ADModel & model)
  {
    ADData data(model);
    SX q = SX::sym("q", model.nq);
    pinocchio::computeGeneralizedGravity(model, data, to_eigen(q));
    return casadi::Function("gravity", {q}, {to_casadi(data.g)}, {"q"}, {"g"});
  }
} // namespace fndgen_bridge
