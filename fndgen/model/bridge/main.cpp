// fndgen_bridge MODEL OUTDIR GX GY GZ NLOCKED [JOINT VALUE]... NFRAMES [FRAME]... NARMATURE [VALUE]...
// Loads the URDF (or an MJCF file: MODEL ending in .xml) with Pinocchio, locks joints (buildReducedModel),
// sets gravity and the rotor inertia of each remaining joint (model.armature: crba adds it to M's
// diagonal, aba includes it; NARMATURE 0 keeps the parser's), casts the model to casadi::SX and saves
// kinematics, crba, coriolis, gravity, energy, aba, aba_scaled, com and jacobians as casadi Function files.
// The functions take Pinocchio's configuration (nq entries: (cos, sin) for a continuous joint).
// A locked joint's VALUE is its angle (or prismatic position), also for continuous joints.
#include "bridge.hpp"

#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/parsers/mjcf.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <stdexcept>

namespace
{
  int fail(const std::string & message)
  {
    std::cerr << "fndgen_bridge: " << message << std::endl;
    return 1;
  }
} // namespace

int main(int argc, char ** argv)
{
  using namespace fndgen_bridge;
  try
  {
    if (argc < 8)
      return fail("usage: fndgen_bridge MODEL OUTDIR GX GY GZ NLOCKED [JOINT VALUE]... NFRAMES [FRAME]... "
                  "NARMATURE [VALUE]...");
    int a = 1;
    const std::string path = argv[a++], outdir = argv[a++];
    pinocchio::Model full;
    if (path.size() > 4 && path.compare(path.size() - 4, 4, ".xml") == 0)
      pinocchio::mjcf::buildModel(path, full);
    else
      pinocchio::urdf::buildModel(path, full);
    full.gravity.linear() << std::atof(argv[a]), std::atof(argv[a + 1]), std::atof(argv[a + 2]);
    a += 3;

    const int nlocked = std::atoi(argv[a++]);
    std::vector<pinocchio::JointIndex> locked;
    Eigen::VectorXd q_ref = pinocchio::neutral(full);
    for (int k = 0; k < nlocked; ++k, a += 2)
    {
      if (a + 1 >= argc)
        return fail("missing locked joint value");
      const std::string name = argv[a];
      if (!full.existJointName(name))
        return fail("unknown joint to lock: " + name);
      const pinocchio::JointIndex id = full.getJointId(name);
      const int nq = full.joints[id].nq(), iq = full.joints[id].idx_q();
      const double value = std::atof(argv[a + 1]);
      if (full.joints[id].nv() != 1 || nq > 2)
        return fail("only 1-dof joints can be locked: " + name);
      locked.push_back(id);
      if (nq == 1)
        q_ref[iq] = value;
      else
        q_ref.segment<2>(iq) << std::cos(value), std::sin(value);
    }
    pinocchio::Model model =
      locked.empty() ? full : pinocchio::buildReducedModel(full, locked, q_ref);

    if (a >= argc)
      return fail("missing frame count");
    const int nframes = std::atoi(argv[a++]);
    std::vector<std::string> frames;
    for (int k = 0; k < nframes; ++k)
    {
      if (a >= argc)
        return fail("missing frame name");
      frames.push_back(argv[a++]);
      if (!model.existFrame(frames.back()))
        return fail("unknown frame: " + frames.back());
    }

    if (a >= argc)
      return fail("missing armature count");
    const int narmature = std::atoi(argv[a++]);
    if (narmature != 0 && narmature != model.nv)
      return fail("armature needs one value per joint of the model");
    for (int k = 0; k < narmature; ++k)
    {
      if (a >= argc)
        return fail("missing armature value");
      model.armature[k] = std::atof(argv[a++]);
    }

    const ADModel ad_model = model.cast<SX>();
    make_kinematics(ad_model, frames).save(outdir + "/kinematics.casadi");
    make_crba(ad_model).save(outdir + "/crba.casadi");
    make_coriolis(ad_model).save(outdir + "/coriolis.casadi");
    make_gravity(ad_model).save(outdir + "/gravity.casadi");
    make_energy(ad_model).save(outdir + "/energy.casadi");
    make_aba(ad_model).save(outdir + "/aba.casadi");
    make_aba_scaled(ad_model).save(outdir + "/aba_scaled.casadi");
    make_com(ad_model).save(outdir + "/com.casadi");
    make_jacobians(ad_model, frames).save(outdir + "/jacobians.casadi");
  }
  catch (const std::exception & e)
  {
    return fail(e.what());
  }
  return 0;
}
