/* Per-call latency of <robot>_fnd: median, p99, max over N calls after warm-up (C99, one file).

   Build by hand:
     gcc -std=c99 -O3 -DROBOT_HEADER='"lwr7.h"' -DFND=lwr7_fnd -DNDOF=7 -DQ0='{...}'
         -DDEFAULT_GAINS=lwr7_default_gains -I<build> latency_harness.c <build>/<sources>.c -lm
   (benchmarks/latency.py does the same per file, at -O0 for kernels that are not timed.)

   Usage: harness [calls] [states.bin [tau.bin]]
     states.bin: native-endian doubles, records of 5*NDOF values (q, dq, x_d, dx_d, ddx_d), e.g.
     random states within the joint limits written by latency.py; the calls cycle through them.
     Without it, q is q0 plus a small LCG perturbation, dq = 0.1*i, x_d = q0, dx_d = ddx_d = 0.
   tau.bin: first writes tau for every state, in order (untimed; calls may then be 0).
   Only the FND call itself sits between the two clock reads; filling the inputs does not.
   Prints: median_us p99_us max_us sink */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include ROBOT_HEADER

#define REC (5 * NDOF)

#include "bench_timing.h"

int main(int argc, char** argv) {
  int calls = argc > 1 ? atoi(argv[1]) : 100000, warm = 2000, k, i;
  double q[NDOF], dq[NDOF], xd[NDOF], dxd[NDOF], ddxd[NDOF], F[NDOF], te[NDOF], tau[NDOF];
  double K[NDOF * NDOF], D[NDOF * NDOF], q0[NDOF] = Q0, sink = 0.0;
  double *t, *states = NULL;
  long nstates = 0;
  unsigned s = 12345u;
  if (argc > 2 && (nstates = read_states(argv[2], &states)) == 0) {
    fprintf(stderr, "%s: cannot read states (records of %d doubles)\n", argv[2], REC);
    return 2;
  }
  DEFAULT_GAINS(K, D);
  for (i = 0; i < NDOF; ++i) { F[i] = 0.0; te[i] = 0.0; }
  if (argc > 3) {
    FILE* out = fopen(argv[3], "wb");
    long r;
    if (!out) { fprintf(stderr, "%s: cannot write\n", argv[3]); return 2; }
    for (r = 0; r < nstates; ++r) {
      const double* x = states + (size_t)r * REC;
      FND(x, x + NDOF, x + 2 * NDOF, x + 3 * NDOF, x + 4 * NDOF, F, te, 0.0, K, D, tau);
      fwrite(tau, sizeof tau, 1, out);
    }
    fclose(out);
    if (calls < 1) { free(states); return 0; }
  }
  if (calls < 1) { fprintf(stderr, "calls must be >= 1\n"); return 2; }
  t = malloc(sizeof(double) * (size_t)calls);
  if (!t) { fprintf(stderr, "out of memory\n"); return 2; }
  for (k = 0; k < warm + calls; ++k) {
    if (nstates) {
      const double* r = states + (size_t)(k % nstates) * REC;
      memcpy(q, r, sizeof q); memcpy(dq, r + NDOF, sizeof dq); memcpy(xd, r + 2 * NDOF, sizeof xd);
      memcpy(dxd, r + 3 * NDOF, sizeof dxd); memcpy(ddxd, r + 4 * NDOF, sizeof ddxd);
    } else {
      for (i = 0; i < NDOF; ++i) {
        s = 1664525u * s + 1013904223u;
        q[i] = q0[i] + 0.05 * ((double)(s >> 8) / 16777216.0 - 0.5);
        dq[i] = 0.1 * i; xd[i] = q0[i]; dxd[i] = 0.0; ddxd[i] = 0.0;
      }
    }
    {
      double t0 = now_ns();
      FND(q, dq, xd, dxd, ddxd, F, te, 0.0, K, D, tau);
      double t1 = now_ns();
      sink += tau[0];
      if (k >= warm) t[k - warm] = t1 - t0;
    }
  }
  print_quantiles(t, calls, sink);
  free(t);
  free(states);
  return 0;
}
