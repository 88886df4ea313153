/* Random, hostile and singular inputs into every control law of one robot: each call must return a
 * documented status with a finite torque; the momentum observer, stepped with the same inputs, must
 * return a documented status with finite estimates; the task kinematics status 1 and NaN outputs exactly
 * for a non-finite dq. Built with -DROBOT_HEADER, -DROBOT=<name>,
 * -DROBOT_UPPER=<NAME>, -DNDOF. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include ROBOT_HEADER

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define FN(name) CAT(ROBOT, name)
#define OBSERVER_STATE CAT(ROBOT_UPPER, _observer_state)

static unsigned state = 2463534242u;
static double uniform(void) { state ^= state << 13; state ^= state >> 17; state ^= state << 5; return state / 4294967296.0; }

static double hostile(int k) {
  switch (k % 23) {
    case 0: return NAN;
    case 1: return INFINITY;
    case 2: return -INFINITY;
    case 3: return 1e300;
    default: return 4.0 * (uniform() - 0.5);
  }
}

int main(int argc, char** argv) {
  double q[NDOF], dq[NDOF], xd[NDOF], dxd[NDOF], ddxd[NDOF], F[NDOF], te[NDOF], tau[NDOF], K[NDOF * NDOF],
      D[NDOF * NDOF], Od[NDOF * NDOF], x[NDOF], J[NDOF * NDOF], jdq[NDOF], Om[NDOF * NDOF];
  double K_O[NDOF], tau_hat[NDOF], F_hat[NDOF];
  int iterations = argc > 1 ? (int)strtol(argv[1], 0, 10) : 2000, k, i, c, status, counts[4] = {0, 0, 0, 0};
  int observer_counts[5] = {0, 0, 0, 0, 0};
  OBSERVER_STATE obs;
  FN(_default_gains)(K, D);
  for (i = 0; i < NDOF; ++i) { q[i] = 0.1 * i; dq[i] = 0.0; K_O[i] = 50.0; }
  if (FN(_observer_init)(&obs, q, dq) != 0) return 13;
  for (k = 0; k < iterations; ++k) {
    int corrupt = (k % 5 == 0);
    for (i = 0; i < NDOF; ++i) {
      q[i] = (k % 7 == 0) ? 0.0 : 3.0 * (uniform() - 0.5); /* q = 0 is singular for planar robots */
      dq[i] = corrupt && i == k % NDOF ? hostile(k) : uniform() - 0.5;
      xd[i] = uniform(); dxd[i] = uniform(); ddxd[i] = uniform(); F[i] = uniform(); te[i] = uniform();
    }
    if (FN(_inertia)(q, Om, Od) != 0) return 10;
    for (c = 0; c < 5; ++c) {
      switch (c) {
        case 0: status = FN(_fnd)(q, dq, xd, dxd, ddxd, F, te, 1.0, K, D, tau); break;
        case 1: status = FN(_id1)(q, dq, xd, dxd, ddxd, F, te, 0.0, K, D, tau); break;
        case 2: status = FN(_id2)(q, dq, xd, dxd, ddxd, F, te, 0.0, K, D, Od, tau); break;
        case 3: status = FN(_pdplus)(q, dq, xd, dxd, ddxd, K, D, tau); break;
        default: status = FN(_nullspace)(q, dq, xd, dxd, ddxd, F, te, 1.0, K, D, tau); break;
      }
      if (status < 0 || status > 3) { printf("bad status %d\n", status); return 11; }
      for (i = 0; i < NDOF; ++i) {
        if (!isfinite(tau[i])) { printf("non-finite torque, law %d, status %d\n", c, status); return 12; }
      }
      counts[status]++;
    }
    status = FN(_tasks)(q, dq, x, J, jdq);
    for (i = 0, c = 1; i < NDOF; ++i) c &= isfinite(dq[i]) != 0;
    if (status != (c ? 0 : 1) || (status && !(isnan(x[0]) && isnan(J[NDOF * NDOF - 1]) && isnan(jdq[NDOF - 1])))) {
      printf("tasks: status %d for %s dq\n", status, c ? "finite" : "non-finite");
      return 16;
    }
    status = FN(_observer_step)(&obs, q, dq, tau, k % 11 == 0 ? 0.0 : 1e-3, K_O, tau_hat, F_hat);
    if (status < 0 || status > 4) { printf("bad observer status %d\n", status); return 14; }
    for (i = 0; i < NDOF; ++i) {
      if (!isfinite(tau_hat[i]) || !isfinite(F_hat[i])) { printf("non-finite estimate, status %d\n", status); return 15; }
    }
    observer_counts[status]++;
  }
  printf("observer: ok %d, nonfinite %d, singular %d, numerical %d, bad argument %d\n", observer_counts[0],
         observer_counts[1], observer_counts[2], observer_counts[3], observer_counts[4]);
  printf("statuses: ok %d, nonfinite %d, singular %d, numerical %d\n", counts[0], counts[1], counts[2], counts[3]);
  return 0;
}
