/* Per-call latency of <robot>_observer_step and of <robot>_fnd in the same run (C99, one file).
   Built by benchmarks/observer_latency.py (the macros as for latency_harness.c, plus OBSERVER_INIT,
   OBSERVER_STEP, OBSERVER_STATE).

   Usage: harness calls states.bin
     states.bin: records of 5*NDOF doubles (q, dq, x_d, dx_d, ddx_d) as for latency_harness.c; the
     observer steps through them with tau = ddx_d, the FND calls use them as they are. The two
     calls alternate, so both see the same cache and frequency conditions.
   Prints: observer_median_us observer_p99_us fnd_median_us fnd_p99_us sink */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include ROBOT_HEADER

#define REC (5 * NDOF)

#include "bench_timing.h"

int main(int argc, char** argv) {
  int calls = argc > 1 ? atoi(argv[1]) : 0, warm = 2000, k, i;
  double K[NDOF * NDOF], D[NDOF * NDOF], K_O[NDOF], F[NDOF], te[NDOF], tau[NDOF], tau_hat[NDOF], F_hat[NDOF];
  double sink = 0.0, *t_obs, *t_fnd, *states = NULL;
  long nstates;
  OBSERVER_STATE state;
  if (calls < 1 || argc < 3 || (nstates = read_states(argv[2], &states)) == 0) {
    fprintf(stderr, "usage: %s calls states.bin (records of %d doubles)\n", argv[0], REC);
    return 2;
  }
  DEFAULT_GAINS(K, D);
  for (i = 0; i < NDOF; ++i) { F[i] = 0.0; te[i] = 0.0; K_O[i] = 50.0; }
  if (OBSERVER_INIT(&state, states, states + NDOF) != 0) { fprintf(stderr, "observer_init failed\n"); return 2; }
  t_obs = malloc(sizeof(double) * (size_t)calls);
  t_fnd = malloc(sizeof(double) * (size_t)calls);
  if (!t_obs || !t_fnd) { fprintf(stderr, "out of memory\n"); return 2; }
  for (k = 0; k < warm + calls; ++k) {
    const double* r = states + (size_t)(k % nstates) * REC;
    double t0 = now_ns(), t1, t2;
    OBSERVER_STEP(&state, r, r + NDOF, r + 4 * NDOF, 1e-3, K_O, tau_hat, F_hat);
    t1 = now_ns();
    FND(r, r + NDOF, r + 2 * NDOF, r + 3 * NDOF, r + 4 * NDOF, F, te, 0.0, K, D, tau);
    t2 = now_ns();
    sink += tau_hat[0] + tau[0];
    if (k >= warm) { t_obs[k - warm] = t1 - t0; t_fnd[k - warm] = t2 - t1; }
  }
  qsort(t_obs, (size_t)calls, sizeof(double), cmp);
  qsort(t_fnd, (size_t)calls, sizeof(double), cmp);
  printf("%.3f %.3f %.3f %.3f %g\n", t_obs[calls / 2] / 1e3, t_obs[(int)(0.99 * (calls - 1))] / 1e3,
         t_fnd[calls / 2] / 1e3, t_fnd[(int)(0.99 * (calls - 1))] / 1e3, sink);
  free(t_obs);
  free(t_fnd);
  free(states);
  return 0;
}
