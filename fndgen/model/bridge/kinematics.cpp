#include "bridge.hpp"

#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/frames.hpp>

namespace fndgen_bridge
{
  casadi::Function make_kinematics(const ADModel & model, const std::vector<std::string> & frames)
  {
    ADData data(model);
    SX q = SX::sym("q", model.nq);
    pinocchio::forwardKinematics(model, data, to_eigen(q));
    pinocchio::updateFramePlacements(model, data);
    std::vector<SX> outputs;
    std::vector<std::string> names;
    for (std::size_t k = 0; k < frames.size(); ++k)
    {
      const pinocchio::FrameIndex id = model.getFrameId(frames[k]);
      outputs.push_back(to_casadi(data.oMf[id].translation()));
      outputs.push_back(to_casadi(data.oMf[id].rotation()));
      names.push_back("p_" + std::to_string(k));
      names.push_back("R_" + std::to_string(k));
    }
    return casadi::Function("kinematics", {q}, outputs, {"q"}, names);
  }
} // namespace fndgen_bridge
