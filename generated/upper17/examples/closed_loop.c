/* Closed loop in pure C: upper17_fnd (law (25)) on the plant upper17_forward_dynamics (Pinocchio's
 * aba, generated), RK4 with SUBSTEPS steps per 1 ms control period, zero-order hold on the torque.
 *
 * usage: upper17_closed_loop [scenario.txt [trajectory.csv]]
 * scenario.txt holds whitespace-separated keywords followed by numbers (all optional):
 *   duration T | substeps S | q0 <n values> | x_err0 <n values> | K <n*n values> | D <n*n values>
 * The reference is constant: x_d = x(q0) - x_err0 (a step response, as the paper's Sim #2).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "upper17.h"

#define N UPPER17_NDOF

static const double Q0[N] = {0.0, 0.3, -0.3, 0.77, 1.11, 0.47, -1.25, -0.26, 0.56, -0.81, -0.77, 1.11, -0.47, -1.25, 0.26, 0.56, 0.81};

static int read_numbers(FILE* f, double* out, int count) {
  int i;
  for (i = 0; i < count; ++i) {
    if (fscanf(f, "%lf", &out[i]) != 1) return 0;
  }
  return 1;
}

static void step_rk4(double q[N], double dq[N], const double tau[N], double h) {
  double k1q[N], k1v[N], k2q[N], k2v[N], k3q[N], k3v[N], k4q[N], k4v[N], qt[N], vt[N];
  int i;
  for (i = 0; i < N; ++i) k1q[i] = dq[i];
  upper17_forward_dynamics(q, dq, tau, k1v);
  for (i = 0; i < N; ++i) { qt[i] = q[i] + 0.5 * h * k1q[i]; vt[i] = dq[i] + 0.5 * h * k1v[i]; k2q[i] = vt[i]; }
  upper17_forward_dynamics(qt, vt, tau, k2v);
  for (i = 0; i < N; ++i) { qt[i] = q[i] + 0.5 * h * k2q[i]; vt[i] = dq[i] + 0.5 * h * k2v[i]; k3q[i] = vt[i]; }
  upper17_forward_dynamics(qt, vt, tau, k3v);
  for (i = 0; i < N; ++i) { qt[i] = q[i] + h * k3q[i]; vt[i] = dq[i] + h * k3v[i]; k4q[i] = vt[i]; }
  upper17_forward_dynamics(qt, vt, tau, k4v);
  for (i = 0; i < N; ++i) {
    q[i] += h / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i]);
    dq[i] += h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
  }
}

int main(int argc, char** argv) {
  static double K[N * N], D[N * N];
  double q[N], dq[N], x_err0[N], x[N], J[N * N], Jdot_dq[N], x_d[N], zero[N], tau[N], tau_max[N];
  double duration = 3.0, dt = 1e-3;
  int substeps = 4, steps, k, s, i, status, worst_status = 0;
  char key[32];
  FILE* csv = NULL;

  upper17_default_gains(K, D);
  for (i = 0; i < N; ++i) { q[i] = Q0[i]; dq[i] = 0.0; x_err0[i] = 0.0; zero[i] = 0.0; tau_max[i] = 0.0; }
  if (argc > 1) {
    FILE* f = fopen(argv[1], "r");
    if (!f) { fprintf(stderr, "cannot open %s\n", argv[1]); return 2; }
    while (fscanf(f, "%31s", key) == 1) {
      int ok = 1;
      if (!strcmp(key, "duration")) ok = read_numbers(f, &duration, 1);
      else if (!strcmp(key, "substeps")) { double v; ok = read_numbers(f, &v, 1); substeps = (int)v; }
      else if (!strcmp(key, "q0")) ok = read_numbers(f, q, N);
      else if (!strcmp(key, "x_err0")) ok = read_numbers(f, x_err0, N);
      else if (!strcmp(key, "K")) ok = read_numbers(f, K, N * N);
      else if (!strcmp(key, "D")) ok = read_numbers(f, D, N * N);
      else ok = 0;
      if (!ok || substeps < 1) { fprintf(stderr, "%s: bad entry '%s'\n", argv[1], key); fclose(f); return 2; }
    }
    fclose(f);
  }
  if (argc > 2 && !(csv = fopen(argv[2], "w"))) { fprintf(stderr, "cannot write %s\n", argv[2]); return 2; }

  upper17_tasks(q, dq, x, J, Jdot_dq);
  for (i = 0; i < N; ++i) x_d[i] = x[i] - x_err0[i];
  steps = (int)(duration / dt + 0.5);
  for (k = 0; k <= steps; ++k) {
    status = upper17_fnd(q, dq, x_d, zero, zero, zero, zero, 0.0, K, D, tau);
    if (status > worst_status) worst_status = status;
    if (csv) {
      fprintf(csv, "%.17g", k * dt);
      for (i = 0; i < N; ++i) fprintf(csv, ",%.17g", q[i]);
      for (i = 0; i < N; ++i) fprintf(csv, ",%.17g", dq[i]);
      for (i = 0; i < N; ++i) fprintf(csv, ",%.17g", tau[i]);
      fprintf(csv, "\n");
    }
    for (i = 0; i < N; ++i) if (fabs(tau[i]) > tau_max[i]) tau_max[i] = fabs(tau[i]);
    if (k == steps) break;
    for (s = 0; s < substeps; ++s) step_rk4(q, dq, tau, dt / substeps);
  }
  if (csv) fclose(csv);

  upper17_tasks(q, dq, x, J, Jdot_dq);
  printf("%s after %.3f s (RK4, %d substeps per 1 ms), worst status %d\n", "upper17", duration, substeps,
         worst_status);
  printf("final task errors:");
  for (i = 0; i < N; ++i) printf(" %.3e", x[i] - x_d[i]);
  printf("\nmax |tau|:");
  for (i = 0; i < N; ++i) printf(" %.3f", tau_max[i]);
  printf("\n");
  return worst_status == 0 ? 0 : 1;
}
