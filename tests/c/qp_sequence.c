/* The embedded QP (OSQP or DAQP backend, -DQP_DAQP) along a fixed sequence of states, warm started from
   one solve to the next: prints status, iterations and tau (hex floats, exact) per solve, for comparing
   builds of the same sources (e.g. x86-64 against AArch64), and how many torques sit at a bound. Torque
   bounds derive from the unconstrained law, so most solves have active bounds. usage: qp_sequence [solves] */
#include <stdio.h>
#include <stdlib.h>
#include ROBOT_HEADER
#include QP_HEADER

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define FN(name) CAT(ROBOT, name)
#define WORKSPACE CAT(ROBOT, _qp_workspace)

static unsigned seed = 12345u;
static double uniform(void) { /* [0, 1) */
  seed = 1664525u * seed + 1013904223u;
  return (seed >> 8) / 16777216.0;
}

static WORKSPACE work;

int main(int argc, char** argv) {
  static const double q0[NDOF] = Q0_INIT;
  double K[NDOF * NDOF], D[NDOF * NDOF], q[NDOF], dq[NDOF], x[NDOF], J[NDOF * NDOF], Jdot_dq[NDOF];
  double x_d[NDOF], dx_d[NDOF], ddx_d[NDOF], zero[NDOF] = {0}, law[NDOF], lo[NDOF], hi[NDOF], tau[NDOF];
  int solves = argc > 1 ? atoi(argv[1]) : 200, k, i, status, iterations, info, bound;
#ifdef QP_DAQP
  FN(_qp_init)(&work);
#else
  int polished;
  double prim, dual;
  if (FN(_qp_init)(&work, 0) != 0) return 2;
#endif
  FN(_default_gains)(K, D);
  for (k = 0; k < solves; ++k) {
    int metric = k % 2;
    for (i = 0; i < NDOF; ++i) {
      q[i] = q0[i] + 0.6 * (uniform() - 0.5);
      dq[i] = 2.0 * (uniform() - 0.5);
    }
    FN(_tasks)(q, dq, x, J, Jdot_dq);
    for (i = 0; i < NDOF; ++i) {
      x_d[i] = x[i] + 0.2 * (uniform() - 0.5);
      dx_d[i] = uniform() - 0.5;
      ddx_d[i] = uniform() - 0.5;
    }
    FN(_fnd)(q, dq, x_d, dx_d, ddx_d, zero, zero, 0.0, K, D, law);
    for (i = 0; i < NDOF; ++i) {
      hi[i] = (0.3 + 0.6 * uniform()) * (law[i] < 0 ? -law[i] : law[i]) + 0.1;
      lo[i] = -hi[i] * (0.5 + uniform());
    }
    if (metric == 0) FN(_fnd_qp)(&work, q, dq, x_d, dx_d, ddx_d, zero, zero, 0.0, K, D, lo, hi, tau, &status);
    else FN(_identity_qp)(&work, q, dq, x_d, dx_d, ddx_d, zero, zero, 0.0, K, D, lo, hi, tau, &status);
#ifdef QP_DAQP
    FN(_qp_last_info)(&work, &iterations, &info);
#else
    FN(_qp_last_info)(&work, &iterations, &info, &polished, &prim, &dual);
#endif
    for (i = 0, bound = 0; i < NDOF; ++i) bound += tau[i] == lo[i] || tau[i] == hi[i];
    printf("%d %s status %d iterations %d info %d bounds %d tau", k, metric ? "identity" : "fnd", status, iterations,
           info, bound);
    for (i = 0; i < NDOF; ++i) printf(" %a", tau[i]);
    printf("\n");
  }
  return 0;
}
