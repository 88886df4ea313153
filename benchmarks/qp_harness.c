/* Per-call latency of the embedded QP controller <robot>_fnd_qp next to the closed-form <robot>_fnd,
   in one process (C99, one file; docs/qp.md "Latency"). Driven by benchmarks/qp_latency.py.

   Build (qp_latency.py does this): compile with
     -DROBOT_HEADER='"<robot>.h"' -DQP_HEADER='"<robot>_qp.h"' -DFND=<robot>_fnd -DFNDQP=<robot>_fnd_qp
     -DNDOF=n -DDEFAULT_GAINS=<robot>_default_gains -DSETTINGS=<robot>_qp_set_settings
   and link with the build's sources, the QP sources of qp.json and -lm.

   Usage: qp_harness calls states.bin [warm_start]
     states.bin: native-endian doubles, records of 5*NDOF values (q, dq, x_d, dx_d, ddx_d); calls cycle
     through them. warm_start: 1 (default, the build's setting) or 0.
   Per state, untimed: tau_F = <robot>_fnd(state); bounds
     inactive: tau_max = -tau_min = 2 |tau_F| + 1   (the QP returns tau_F),
     active:   tau_max = -tau_min = 0.5 |tau_F|     (every joint's FND torque is outside its bound).
   Timed (only the call between the clock reads): <robot>_fnd, <robot>_fnd_qp inactive, active.
   Prints one line per case: name median_us p99_us max_us solved_fraction */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include ROBOT_HEADER
#include QP_HEADER

#define REC (5 * NDOF)

#include "bench_timing.h"

static void report(const char* name, double* t, int calls, long solved) {
  qsort(t, (size_t)calls, sizeof(double), cmp);
  printf("%s %.3f %.3f %.3f %.4f\n", name, t[calls / 2] / 1e3, t[(int)(0.99 * (calls - 1))] / 1e3,
         t[calls - 1] / 1e3, (double)solved / calls);
}

int main(int argc, char** argv) {
  int calls = argc > 1 ? atoi(argv[1]) : 20000, warm = 500, k, i, c;
  int warm_start = argc > 3 ? atoi(argv[3]) : 1;
  double tau[NDOF], F[NDOF], te[NDOF], K[NDOF * NDOF], D[NDOF * NDOF], sink = 0.0;
  double *t, *states = NULL, *lo_in, *hi_in, *lo_act, *hi_act;
  long nstates, solved;
  if (calls < 1 || argc < 3) { fprintf(stderr, "usage: qp_harness calls states.bin [warm_start]\n"); return 2; }
  if ((nstates = read_states(argv[2], &states)) == 0) {
    fprintf(stderr, "%s: cannot read states (records of %d doubles)\n", argv[2], REC);
    return 2;
  }
  t = malloc(sizeof(double) * (size_t)calls);
  lo_in = malloc(sizeof(double) * NDOF * (size_t)nstates);
  hi_in = malloc(sizeof(double) * NDOF * (size_t)nstates);
  lo_act = malloc(sizeof(double) * NDOF * (size_t)nstates);
  hi_act = malloc(sizeof(double) * NDOF * (size_t)nstates);
  if (!t || !lo_in || !hi_in || !lo_act || !hi_act) { fprintf(stderr, "out of memory\n"); return 2; }
  DEFAULT_GAINS(K, D);
  SETTINGS(0.0, 0.0, 0, warm_start, 1);
  for (i = 0; i < NDOF; ++i) { F[i] = 0.0; te[i] = 0.0; }
  for (k = 0; k < nstates; ++k) {
    const double* r = states + (size_t)k * REC;
    FND(r, r + NDOF, r + 2 * NDOF, r + 3 * NDOF, r + 4 * NDOF, F, te, 0.0, K, D, tau);
    for (i = 0; i < NDOF; ++i) {
      hi_in[k * NDOF + i] = 2.0 * fabs(tau[i]) + 1.0;
      lo_in[k * NDOF + i] = -hi_in[k * NDOF + i];
      hi_act[k * NDOF + i] = 0.5 * fabs(tau[i]);
      lo_act[k * NDOF + i] = -hi_act[k * NDOF + i];
    }
  }
  for (c = 0; c < 3; ++c) {
    solved = 0;
    for (k = 0; k < warm + calls; ++k) {
      long s = k % nstates;
      const double* r = states + (size_t)s * REC;
      int status = 0;
      double t0, t1;
      if (c == 0) {
        t0 = now_ns();
        FND(r, r + NDOF, r + 2 * NDOF, r + 3 * NDOF, r + 4 * NDOF, F, te, 0.0, K, D, tau);
        t1 = now_ns();
      } else {
        const double* lo = c == 1 ? lo_in + s * NDOF : lo_act + s * NDOF;
        const double* hi = c == 1 ? hi_in + s * NDOF : hi_act + s * NDOF;
        t0 = now_ns();
        FNDQP(r, r + NDOF, r + 2 * NDOF, r + 3 * NDOF, r + 4 * NDOF, F, te, 0.0, K, D, lo, hi, tau, &status);
        t1 = now_ns();
      }
      sink += tau[0];
      if (k >= warm) { t[k - warm] = t1 - t0; solved += status == 0; }
    }
    report(c == 0 ? "fnd" : c == 1 ? "fnd_qp_inactive" : "fnd_qp_active", t, calls, solved);
  }
  fprintf(stderr, "sink %g\n", sink);
  free(t); free(states); free(lo_in); free(hi_in); free(lo_act); free(hi_act);
  return 0;
}
