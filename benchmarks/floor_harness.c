/* Per-call latency of one CasADi-generated kernel KERNEL(q, dq, w...): median, p99, max (C99).

   Build: gcc -std=c99 <flags> -DKERNEL=name -DNDOF=n -I<dir> floor_harness.c <dir>/name.c -lm
   Usage: harness calls states.bin
     states.bin: records of 5*NDOF doubles (q, dq, x_d, dx_d, ddx_d) as latency_harness.c reads them.
     Input 0 is q, input 1 dq (when the kernel has one), the inputs after it come from the record's
     x_d, dx_d, ddx_d, then a fixed LCG sequence in (-0.5, 0.5). Only the kernel call is timed.
   Prints: median_us p99_us max_us sink */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define STR_(a) #a
#define STR(a) STR_(a)
#include STR(KERNEL.h)

#define REC (5 * NDOF)
#include "bench_timing.h"

/* Nonzeros of a CasADi sparsity: {nrow, ncol, 1} is dense, else {nrow, ncol, colind[ncol + 1], row[nnz]}. */
static casadi_int nnz(const casadi_int* sp) { return sp[2] == 1 ? sp[0] * sp[1] : sp[2 + sp[1]]; }

int main(int argc, char** argv) {
  int calls = argc > 1 ? atoi(argv[1]) : 100000, warm = 2000, k;
  casadi_int n_arg, n_res, n_iw, n_w, i, j;
  double *states = NULL, *t, sink = 0.0;
  long nstates;
  unsigned s = 12345u;
  if (argc < 3 || (nstates = read_states(argv[2], &states)) == 0) {
    fprintf(stderr, "usage: harness calls states.bin (records of %d doubles)\n", REC);
    return 2;
  }
  CAT(KERNEL, _work)(&n_arg, &n_res, &n_iw, &n_w);
  {
    const casadi_int n_in = CAT(KERNEL, _n_in)(), n_out = CAT(KERNEL, _n_out)();
    const double** arg = malloc(sizeof(double*) * (size_t)n_arg);
    double** res = malloc(sizeof(double*) * (size_t)n_res);
    casadi_int* iw = malloc(sizeof(casadi_int) * (size_t)(n_iw + 1));
    double* w = malloc(sizeof(double) * (size_t)(n_w + 1));
    double* in[64];
    double* out[64];
    casadi_int nnz_in[64];
    t = malloc(sizeof(double) * (size_t)calls);
    if (n_in > 64 || n_out > 64 || !arg || !res || !iw || !w || !t) { fprintf(stderr, "out of memory\n"); return 2; }
    for (i = 0; i < n_in; ++i) {
      nnz_in[i] = nnz(CAT(KERNEL, _sparsity_in)(i));
      in[i] = malloc(sizeof(double) * (size_t)(nnz_in[i] + 1));
      for (j = 0; j < nnz_in[i]; ++j) {
        s = 1664525u * s + 1013904223u;
        in[i][j] = (double)(s >> 8) / 16777216.0 - 0.5;
      }
      arg[i] = in[i];
    }
    for (i = 0; i < n_out; ++i) {
      out[i] = malloc(sizeof(double) * (size_t)(nnz(CAT(KERNEL, _sparsity_out)(i)) + 1));
      res[i] = out[i];
    }
    for (k = 0; k < warm + calls; ++k) {
      const double* r = states + (size_t)(k % nstates) * REC;
      for (i = 0; i < n_in && i < 5; ++i)
        if (nnz_in[i] == NDOF) memcpy(in[i], r + i * NDOF, sizeof(double) * NDOF);
      {
        double t0 = now_ns();
        KERNEL(arg, res, iw, w, 0);
        double t1 = now_ns();
        sink += out[0][0];
        if (k >= warm) t[k - warm] = t1 - t0;
      }
    }
  }
  qsort(t, (size_t)calls, sizeof(double), cmp);
  printf("%.3f %.3f %.3f %g\n", t[calls / 2] / 1e3, t[(int)(0.99 * (calls - 1))] / 1e3, t[calls - 1] / 1e3, sink);
  return 0;
}
