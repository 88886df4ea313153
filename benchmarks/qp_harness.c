/* Per-call latency of the embedded QP controller <robot>_fnd_qp next to the closed-form <robot>_fnd, on
   the same states, in one process (C99, one file; docs/qp.md "Latency"). Driven by benchmarks/qp_latency.py.

   Build (qp_latency.py does this): compile with
     -DROBOT_HEADER='"<robot>.h"' -DQP_HEADER='"<robot>_qp.h"' -DROBOT=<robot> -DNDOF=n
   (include folders: the build, qp/, qp/osqp, qp/osqp/inc/public) and link with the build's sources, the QP sources
   of qp.json and -lm. With -DWITH_DAQP, also link qp_harness_daqp.c and the sources of a DAQP build of the
   same robot (`fndgen build --qp-solver daqp`, API renamed, see there): the same states then also go
   through the DAQP backend's <robot>_fnd_qp (a dense dual active-set solver).

   Usage: qp_harness calls states.bin gains.bin [key=value ...]
     states.bin: native-endian doubles, records of 7*NDOF values (q, dq, x_d, dx_d, ddx_d, tau_min, tau_max),
       called in file order (a closed-loop trajectory: consecutive states, each call warm started from the
       previous one), cycling; at each pass the solver is reset (cold start), as a loop starting anew.
     gains.bin: K then D (NDOF*NDOF each, column-major).
     keys: warm=1 polish=1 eps=<abs=rel> check=<check_termination> arho=<adaptive_rho_interval>
       maxiter=<n> budget_us=<wall-time budget, 0 = none> (the build's settings when absent).
   One <robot>_qp_workspace, bound to OSQP instance 0 of the build.
   Timed (only the call between the clock reads): <robot>_fnd, <robot>_fnd_qp, and the DAQP backend's. Prints one line per case, key=value pairs:
     case median_us p99_us max_us solved it_med it_p99 it_max active [active_med/p99/max_us] [rel_err_max]
   and cpu_median/p99/max_us (the thread's CPU time of the same calls, clock reads included: without the
   time the thread was preempted), where active is the fraction of calls whose torque touches a bound (1e-9 relative), the active_* times
   are over those calls, and rel_err_max (DAQP) is max |tau_daqp - tau_osqp| / (1 + |tau_osqp|) over
   calls both solved. */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#include ROBOT_HEADER
#include QP_HEADER
#include "osqp.h"

#define REC (7 * NDOF)
#define WORKSPACE CAT(ROBOT, _qp_workspace)
#define INIT CAT(ROBOT, _qp_init)
#define FND CAT(ROBOT, _fnd)
#define FNDQP CAT(ROBOT, _fnd_qp)
#define QPDATA CAT(ROBOT, _qp_fnd_data)
#define SETTINGS CAT(ROBOT, _qp_set_settings)
#define BUDGET CAT(ROBOT, _qp_set_budget)
#define RESET CAT(ROBOT, _qp_reset)
#define INFO CAT(ROBOT, _qp_last_info)

#include "bench_timing.h"

static double arg(int argc, char** argv, const char* key, double dflt) {
  int i;
  size_t k = strlen(key);
  for (i = 4; i < argc; ++i)
    if (strncmp(argv[i], key, k) == 0 && argv[i][k] == '=') return atof(argv[i] + k + 1);
  return dflt;
}

static int at_bound(const double* tau, const double* lo, const double* hi) {
  int i;
  for (i = 0; i < NDOF; ++i) {
    double tol = 1e-9 * (1.0 + fabs(tau[i]));
    if (tau[i] <= lo[i] + tol || tau[i] >= hi[i] - tol) return 1;
  }
  return 0;
}

static double pct(double* v, int k, double p) {  /* sorts v */
  if (k == 0) return NAN;
  qsort(v, (size_t)k, sizeof(double), cmp);
  return v[(int)(p * (k - 1))];
}

static double cpu_ns(void) {  /* this thread's CPU time: excludes the time the thread was preempted */
  struct timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e9 * (double)t.tv_sec + (double)t.tv_nsec;
}

static void report_cpu(double* c, int calls) {
  printf(" cpu_median=%.3f cpu_p99=%.3f cpu_max=%.3f", pct(c, calls, 0.5) / 1e3, pct(c, calls, 0.99) / 1e3,
         pct(c, calls, 1.0) / 1e3);
}

static void report(const char* name, double* t, double* it, double* ta, int calls, int nact, long solved,
                   double err, double* cpu) {
  double med = pct(t, calls, 0.5), p99 = pct(t, calls, 0.99), mx = pct(t, calls, 1.0);
  printf("case=%s median=%.3f p99=%.3f max=%.3f solved=%.5f", name, med / 1e3, p99 / 1e3, mx / 1e3,
         (double)solved / calls);
  if (it) printf(" it_med=%.0f it_p99=%.0f it_max=%.0f", pct(it, calls, 0.5), pct(it, calls, 0.99), pct(it, calls, 1.0));
  if (ta) printf(" active=%.5f active_med=%.3f active_p99=%.3f active_max=%.3f", (double)nact / calls,
                 pct(ta, nact, 0.5) / 1e3, pct(ta, nact, 0.99) / 1e3, pct(ta, nact, 1.0) / 1e3);
  if (!isnan(err)) printf(" rel_err_max=%.3g", err);
  if (cpu) report_cpu(cpu, calls);
  printf("\n");
}

#ifdef WITH_DAQP
/* qp_harness_daqp.c: the DAQP backend's <robot>_fnd_qp; returns its status */
int daqp_call(const double* r, const double* F, const double* te, const double* K, const double* D,
              double* tau, int* iters, int first, int cold, int warm_start);
#endif

static WORKSPACE work;  /* bound to OSQP instance 0 of the build */

int main(int argc, char** argv) {
  int calls = argc > 1 ? atoi(argv[1]) : 0, k, i, nact;
  double tau[NDOF], F[NDOF], te[NDOF], K[NDOF * NDOF], D[NDOF * NDOF], sink = 0.0, *gains = NULL;
  double *t, *it, *ta, *cpu, *states = NULL, *ref_tau, budget;
  long nstates, solved;
  int warm_start, polish, max_iter;
  if (calls < 1 || argc < 4) { fprintf(stderr, "usage: qp_harness calls states.bin gains.bin [key=value ...]\n"); return 2; }
  if ((nstates = read_states(argv[2], &states)) == 0) {
    fprintf(stderr, "%s: cannot read states (records of %d doubles)\n", argv[2], REC);
    return 2;
  }
  {
    FILE* f = fopen(argv[3], "rb");
    gains = malloc(sizeof(double) * 2 * NDOF * NDOF);
    if (!f || !gains || fread(gains, sizeof(double), 2 * NDOF * NDOF, f) != 2 * NDOF * NDOF) {
      fprintf(stderr, "%s: cannot read K, D\n", argv[3]);
      return 2;
    }
    fclose(f);
    memcpy(K, gains, sizeof K); memcpy(D, gains + NDOF * NDOF, sizeof D);
  }
  t = malloc(sizeof(double) * (size_t)calls);
  it = malloc(sizeof(double) * (size_t)calls);
  ta = malloc(sizeof(double) * (size_t)calls);
  cpu = malloc(sizeof(double) * (size_t)calls);
  ref_tau = malloc(sizeof(double) * NDOF * (size_t)nstates);
  if (!t || !it || !ta || !cpu || !ref_tau) { fprintf(stderr, "out of memory\n"); return 2; }
  warm_start = (int)arg(argc, argv, "warm", 1);
  polish = (int)arg(argc, argv, "polish", 1);
  max_iter = (int)arg(argc, argv, "maxiter", 0);
  budget = arg(argc, argv, "budget_us", 0.0);
  if (INIT(&work, 0)) { fprintf(stderr, "cannot bind OSQP instance 0\n"); return 2; }
  SETTINGS(&work, arg(argc, argv, "eps", 0.0), arg(argc, argv, "eps", 0.0), max_iter, warm_start, polish);
  {
    OSQPSettings* s = work.solver->settings;  /* settings the API does not set */
    s->check_termination = (OSQPInt)arg(argc, argv, "check", (double)s->check_termination);
    s->adaptive_rho_interval = (OSQPInt)arg(argc, argv, "arho", (double)s->adaptive_rho_interval);
  }
  BUDGET(&work, budget * 1e-6);
  for (i = 0; i < NDOF; ++i) { F[i] = 0.0; te[i] = 0.0; }

  /* <robot>_fnd */
  for (k = 0; k < calls; ++k) {
    const double* r = states + (size_t)(k % nstates) * REC;
    double t0 = now_ns(), t1;
    FND(r, r + NDOF, r + 2 * NDOF, r + 3 * NDOF, r + 4 * NDOF, F, te, 0.0, K, D, tau);
    t1 = now_ns();
    sink += tau[0];
    t[k] = t1 - t0;
  }
  report("fnd", t, NULL, NULL, calls, 0, calls, NAN, NULL);

  /* <robot>_fnd_qp (embedded OSQP) */
  solved = 0; nact = 0;
  for (k = 0; k < calls; ++k) {
    long s = k % nstates;
    const double* r = states + (size_t)s * REC;
    int status = 0, iters = 0;
    double t0, t1;
    double c0, c1;
    if (s == 0) RESET(&work);
    c0 = cpu_ns();
    t0 = now_ns();
    FNDQP(&work, r, r + NDOF, r + 2 * NDOF, r + 3 * NDOF, r + 4 * NDOF, F, te, 0.0, K, D, r + 5 * NDOF, r + 6 * NDOF, tau, &status);
    t1 = now_ns();
    c1 = cpu_ns();
    cpu[k] = c1 - c0;
    INFO(&work, &iters, NULL, NULL, NULL, NULL);
    sink += tau[0];
    t[k] = t1 - t0; it[k] = iters;
    solved += status == 0;
    if (at_bound(tau, r + 5 * NDOF, r + 6 * NDOF)) ta[nact++] = t1 - t0;
    if (k < nstates) memcpy(ref_tau + s * NDOF, tau, sizeof tau);
    for (i = 0; i < NDOF; ++i)
      if (!isfinite(tau[i]) || tau[i] < r[5 * NDOF + i] || tau[i] > r[6 * NDOF + i]) {
        fprintf(stderr, "state %ld: torque %d not finite or out of bounds\n", s, i);
        return 1;
      }
    if (k < nstates && status != 0) ref_tau[s * NDOF] = NAN;
  }
  report("fnd_qp", t, it, ta, calls, nact, solved, NAN, cpu);

#ifdef WITH_DAQP
  {
    double err = 0.0;
    solved = 0; nact = 0;
    for (k = 0; k < calls; ++k) {
      long s = k % nstates;
      const double* r = states + (size_t)s * REC;
      int iters = 0, flag;
      double t0, t1;
      double c0 = cpu_ns(), c1;
      t0 = now_ns();
      flag = daqp_call(r, F, te, K, D, tau, &iters, k == 0, s == 0, warm_start);
      t1 = now_ns();
      c1 = cpu_ns();
      cpu[k] = c1 - c0;
      sink += tau[0];
      t[k] = t1 - t0; it[k] = iters;
      solved += flag == 0;
      if (at_bound(tau, r + 5 * NDOF, r + 6 * NDOF)) ta[nact++] = t1 - t0;
      for (i = 0; i < NDOF; ++i)
        if (!isfinite(tau[i]) || tau[i] < r[5 * NDOF + i] || tau[i] > r[6 * NDOF + i]) {
          fprintf(stderr, "state %ld: DAQP torque %d not finite or out of bounds\n", s, i);
          return 1;
        }
      if (flag == 0 && !isnan(ref_tau[s * NDOF]))
        for (i = 0; i < NDOF; ++i) {
          double e = fabs(tau[i] - ref_tau[s * NDOF + i]) / (1.0 + fabs(ref_tau[s * NDOF + i]));
          if (e > err) err = e;
        }
    }
    report("daqp", t, it, ta, calls, nact, solved, err, cpu);
  }
#endif
  fprintf(stderr, "sink %g\n", sink);
  free(t); free(it); free(ta); free(cpu); free(ref_tau); free(states); free(gains);
  return 0;
}
