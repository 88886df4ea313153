/* Per-call latency of <robot>_fnd in the real type of its build (fndgen build --real float | double):
   median, p99, max over N calls cycling through the states, after warm-up (C99, one file).

   benchmarks/float_accuracy.py compiles it once per build, as benchmarks/latency.py does latency_harness.c,
   with -DREAL=float or -DREAL=double besides ROBOT_HEADER, FND, NDOF and DEFAULT_GAINS.

   Usage: harness calls states.bin
     states.bin: native-endian doubles, records of 5*NDOF values (q, dq, x_d, dx_d, ddx_d); they are
     converted to REAL once, before the timed calls.
   Only the FND call itself sits between the two clock reads.
   Prints: median_us p99_us max_us sink */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include ROBOT_HEADER

#define REC (5 * NDOF)

#include "bench_timing.h"

int main(int argc, char** argv) {
  int calls = argc > 1 ? atoi(argv[1]) : 100000, warm = 2000, k;
  REAL K[NDOF * NDOF], D[NDOF * NDOF], F[NDOF], te[NDOF], tau[NDOF], *x;
  double *t, *states = NULL, sink = 0.0;
  long nstates = 0, i;
  if (argc < 3 || (nstates = read_states(argv[2], &states)) == 0) {
    fprintf(stderr, "usage: %s calls states.bin (records of %d doubles)\n", argv[0], REC);
    return 2;
  }
  if (calls < 1) { fprintf(stderr, "calls must be >= 1\n"); return 2; }
  x = malloc(sizeof(REAL) * REC * (size_t)nstates);
  t = malloc(sizeof(double) * (size_t)calls);
  if (!x || !t) { fprintf(stderr, "out of memory\n"); return 2; }
  for (i = 0; i < REC * nstates; ++i) x[i] = (REAL)states[i];
  DEFAULT_GAINS(K, D);
  for (i = 0; i < NDOF; ++i) { F[i] = 0; te[i] = 0; }
  for (k = 0; k < warm + calls; ++k) {
    const REAL* r = x + (size_t)(k % nstates) * REC;
    double t0 = now_ns();
    FND(r, r + NDOF, r + 2 * NDOF, r + 3 * NDOF, r + 4 * NDOF, F, te, 0, K, D, tau);
    double t1 = now_ns();
    sink += tau[0];
    if (k >= warm) t[k - warm] = t1 - t0;
  }
  print_quantiles(t, calls, sink);
  free(t);
  free(x);
  free(states);
  return 0;
}
