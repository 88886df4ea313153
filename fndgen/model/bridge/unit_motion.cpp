// The velocity-level algorithms in one translation unit: they share the kinematics passes.
#include "coriolis.cpp"
#include "jacobians.cpp"
#include "energy.cpp"
#include "kinematics.cpp"
