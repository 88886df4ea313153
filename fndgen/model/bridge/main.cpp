// fndgen_bridge MODEL OUTDIR
// MODEL is the reduced Pinocchio model as fndgen.model.bridge_build.write_model writes it (joints, bodies,
// rotor inertia, frames, gravity, and the frames whose kinematics are exported). The model is rebuilt on the bridge's joint
// collection, cast to casadi::SX, and kinematics, crba, coriolis, gravity, energy, aba, aba_scaled, com and
// jacobians are saved as casadi Function files. The functions take Pinocchio's configuration (nq entries:
// (cos, sin) for a continuous joint).
#include "bridge.hpp"

#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <stdexcept>

namespace
{
  typedef pinocchio::ModelTpl<double, 0, fndgen_bridge::JointCollectionTpl> Model;
  typedef Model::JointModel JointModel;

  /// Whitespace-separated words and numbers, and whole lines for names.
  class Reader
  {
  public:
    explicit Reader(const std::string & path)
    : in_(path)
    {
      if (!in_)
        throw std::runtime_error("cannot read " + path);
    }

    std::string word()
    {
      std::string w;
      if (!(in_ >> w))
        throw std::runtime_error("the model file ends early");
      return w;
    }

    void expect(const std::string & keyword)
    {
      const std::string w = word();
      if (w != keyword)
        throw std::runtime_error("expected '" + keyword + "' in the model file, found '" + w + "'");
    }

    double number()
    {
      const std::string w = word();
      char * end = nullptr;
      const double v = std::strtod(w.c_str(), &end);
      if (end == w.c_str() || *end != '\0')
        throw std::runtime_error("not a number in the model file: '" + w + "'");
      return v;
    }

    long count()
    {
      return static_cast<long>(number());
    }

    std::string name()
    {
      std::string line;
      std::getline(in_ >> std::ws, line);
      return line;
    }

    pinocchio::SE3 placement()
    {
      Eigen::Matrix3d R;
      Eigen::Vector3d p;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          R(i, j) = number();
      for (int i = 0; i < 3; ++i)
        p[i] = number();
      return pinocchio::SE3(R, p);
    }

  private:
    std::ifstream in_;
  };

  JointModel joint_model(const std::string & type, const Eigen::Vector3d & axis)
  {
    typedef fndgen_bridge::JointCollectionTpl<double, 0> J;
    if (type == "JointModelRevoluteUnaligned")
      return J::JointModelRevoluteUnaligned(axis);
    if (type == "JointModelRevoluteUnboundedUnaligned")
      return J::JointModelRevoluteUnboundedUnaligned(axis);
    if (type == "JointModelPrismaticUnaligned")
      return J::JointModelPrismaticUnaligned(axis);
    const std::map<std::string, JointModel> aligned = {
      {"JointModelRX", J::JointModelRX()},
      {"JointModelRY", J::JointModelRY()},
      {"JointModelRZ", J::JointModelRZ()},
      {"JointModelRUBX", J::JointModelRUBX()},
      {"JointModelRUBY", J::JointModelRUBY()},
      {"JointModelRUBZ", J::JointModelRUBZ()},
      {"JointModelPX", J::JointModelPX()},
      {"JointModelPY", J::JointModelPY()},
      {"JointModelPZ", J::JointModelPZ()}};
    const auto found = aligned.find(type);
    if (found == aligned.end())
      throw std::runtime_error(
        "joint type " + type + " is not one of the bridge's revolute, continuous and prismatic joints");
    return found->second;
  }

  /// The model of the file, and the frames to export.
  Model read_model(const std::string & path, std::vector<std::string> & exported)
  {
    Reader in(path);
    in.expect("fndgen-bridge-model");
    in.expect("1");
    Model model;
    in.expect("gravity");
    for (int i = 0; i < 3; ++i)
      model.gravity.linear()[i] = in.number();
    in.expect("joints");
    const long njoints = in.count();
    for (long k = 0; k < njoints; ++k)
    {
      in.expect("joint");
      const std::string type = in.word();
      const long parent = in.count();
      Eigen::Vector3d axis;
      for (int i = 0; i < 3; ++i)
        axis[i] = in.number();
      const pinocchio::SE3 placement = in.placement();
      const double mass = in.number();
      Eigen::Vector3d lever;
      for (int i = 0; i < 3; ++i)
        lever[i] = in.number();
      Eigen::Matrix<double, 6, 1> rotational;
      for (int i = 0; i < 6; ++i)
        rotational[i] = in.number();
      const double armature = in.number();
      const pinocchio::JointIndex id =
        model.addJoint(static_cast<pinocchio::JointIndex>(parent), joint_model(type, axis), placement, in.name());
      model.inertias[id] = pinocchio::Inertia(mass, lever, pinocchio::Symmetric3(rotational));
      model.armature[model.joints[id].idx_v()] = armature;
    }
    in.expect("frames");
    const long nframes = in.count();
    for (long k = 0; k < nframes; ++k)
    {
      in.expect("frame");
      const long joint = in.count(), parent = in.count(), type = in.count();
      const pinocchio::SE3 placement = in.placement();
      model.addFrame(
        pinocchio::Frame(
          in.name(), static_cast<pinocchio::JointIndex>(joint), static_cast<pinocchio::FrameIndex>(parent),
          placement, static_cast<pinocchio::FrameType>(type)),
        false);
    }
    in.expect("exported");
    const long nexported = in.count();
    for (long k = 0; k < nexported; ++k)
    {
      exported.push_back(in.name());
      if (!model.existFrame(exported.back()))
        throw std::runtime_error("unknown frame: " + exported.back());
    }
    return model;
  }
} // namespace

int main(int argc, char ** argv)
{
  using namespace fndgen_bridge;
  try
  {
    if (argc != 3)
      throw std::runtime_error("usage: fndgen_bridge MODEL OUTDIR");
    const std::string outdir = argv[2];
    std::vector<std::string> frames;
    const ADModel model = read_model(argv[1], frames).cast<SX>();
    make_kinematics(model, frames).save(outdir + "/kinematics.casadi");
    make_crba(model).save(outdir + "/crba.casadi");
    make_coriolis(model).save(outdir + "/coriolis.casadi");
    make_gravity(model).save(outdir + "/gravity.casadi");
    make_energy(model).save(outdir + "/energy.casadi");
    make_aba(model).save(outdir + "/aba.casadi");
    make_aba_scaled(model).save(outdir + "/aba_scaled.casadi");
    make_com(model).save(outdir + "/com.casadi");
    make_jacobians(model, frames).save(outdir + "/jacobians.casadi");
  }
  catch (const std::exception & e)
  {
    std::cerr << "fndgen_bridge: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}
