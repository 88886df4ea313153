/* The emitted DAQP backend (`fndgen build --qp-solver daqp`) beside the OSQP one in benchmarks/qp_harness.c.
   Both builds define the same API names, so this file is compiled with the DAQP build's wrapper renamed:
   -D<robot>_fnd_qp=daqp_<robot>_fnd_qp (and the other API functions, qp_latency.py does it), with
   -DQP_HEADER='"<daqp build>/qp/<robot>_qp.h"' -DROBOT=<robot> -DNDOF=n. One workspace, set up on the first call. */
#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#include QP_HEADER

#define WORKSPACE CAT(ROBOT, _qp_workspace)

static WORKSPACE work;

int daqp_call(const double* r, const double* F, const double* te, const double* K, const double* D,
              double* tau, int* iters, int first, int cold, int warm_start) {
  int status = -1, flag = 0;
  if (first) {
    CAT(ROBOT, _qp_init)(&work);
    CAT(ROBOT, _qp_set_settings)(&work, 0, warm_start);
  }
  if (cold) CAT(ROBOT, _qp_reset)(&work);
  CAT(ROBOT, _fnd_qp)(&work, r, r + NDOF, r + 2 * NDOF, r + 3 * NDOF, r + 4 * NDOF, F, te, 0.0, K, D,
                      r + 5 * NDOF, r + 6 * NDOF, tau, &status);
  CAT(ROBOT, _qp_last_info)(&work, iters, &flag);
  return status;
}
