// fndgen bridge: Pinocchio's algorithms evaluated on casadi::SX.
// Each algorithm lives in its own translation unit so they compile in parallel.
#pragma once

#include <pinocchio/autodiff/casadi.hpp>
#include <pinocchio/multibody.hpp>

#include <string>
#include <vector>

namespace fndgen_bridge
{
  typedef casadi::SX SX;
  typedef pinocchio::ModelTpl<SX> ADModel;
  typedef pinocchio::DataTpl<SX> ADData;
  typedef Eigen::Matrix<SX, Eigen::Dynamic, 1> ADVector;
  typedef Eigen::Matrix<SX, Eigen::Dynamic, Eigen::Dynamic> ADMatrix;

  /// Eigen vector whose entries are the entries of a casadi column symbol.
  inline ADVector to_eigen(const SX & v)
  {
    ADVector out(v.size1());
    for (casadi_int i = 0; i < v.size1(); ++i)
      out[i] = v(i);
    return out;
  }

  /// casadi dense matrix from an Eigen matrix of SX scalars.
  template<typename Derived>
  SX to_casadi(const Eigen::MatrixBase<Derived> & m)
  {
    SX out = SX::zeros(m.rows(), m.cols());
    for (Eigen::Index j = 0; j < m.cols(); ++j)
      for (Eigen::Index i = 0; i < m.rows(); ++i)
        out(i, j) = m(i, j);
    return out;
  }

  /// (q) -> (p_k, R_k) world placement of each frame (forwardKinematics + updateFramePlacements).
  casadi::Function make_kinematics(const ADModel & model, const std::vector<std::string> & frames);
  /// (q) -> M, the joint-space inertia of crba, symmetrised.
  casadi::Function make_crba(const ADModel & model);
  /// (q, dq) -> C of computeCoriolisMatrix (satisfies dM/dt = C + C^T).
  casadi::Function make_coriolis(const ADModel & model);
  /// (q) -> g of computeGeneralizedGravity.
  casadi::Function make_gravity(const ADModel & model);
  /// (q, dq, tau) -> ddq of aba (forward dynamics).
  casadi::Function make_aba(const ADModel & model);
  /// (q, dq, tau, factors) -> ddq of aba with body b's mass, centre of mass and inertia about it scaled
  /// by factors(3b), factors(3b + 1), factors(3b + 2) (plant.perturbed's model error).
  casadi::Function make_aba_scaled(const ADModel & model);
  /// (q, dq) -> T = dq^T M dq / 2 of computeKineticEnergy (body velocities of forwardKinematics, armature).
  casadi::Function make_energy(const ADModel & model);
  /// (q) -> world position of the centre of mass (centerOfMass).
  casadi::Function make_com(const ADModel & model);
  /// (q, dq) -> (J_k, dJ_k) LOCAL_WORLD_ALIGNED frame Jacobian of each frame and its time variation
  /// (computeJointJacobiansTimeVariation, getFrameJacobian[TimeVariation]), then J_com and dJ_com/dt
  /// (linear rows of computeCentroidalMapTimeVariation over the mass).
  casadi::Function make_jacobians(const ADModel & model, const std::vector<std::string> & frames);
} // namespace fndgen_bridge
