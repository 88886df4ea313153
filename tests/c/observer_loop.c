/* The momentum observer in a pure-C loop over recorded samples.
   in.bin (doubles): steps, dt, K_O[NDOF], q0[NDOF], dq0[NDOF], then per step q, dq, tau (NDOF each).
   out.bin (doubles): per step tau_ext_hat[NDOF], F_ext_hat[NDOF], status. */
#include <stdio.h>
#include <stdlib.h>
#include ROBOT_HEADER

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define FN(name) CAT(ROBOT, name)
#define STATE CAT(ROBOT_UPPER, _observer_state)

static int read_doubles(FILE* f, double* v, int count) { return fread(v, sizeof(double), (size_t)count, f) == (size_t)count; }

int main(int argc, char** argv) {
  double head[2], K_O[NDOF], q[NDOF], dq[NDOF], tau[NDOF], out[2 * NDOF + 1];
  STATE state;
  long k, steps;
  FILE *in, *res;
  if (argc != 3 || !(in = fopen(argv[1], "rb")) || !(res = fopen(argv[2], "wb"))) return 2;
  if (!read_doubles(in, head, 2) || !read_doubles(in, K_O, NDOF) || !read_doubles(in, q, NDOF) ||
      !read_doubles(in, dq, NDOF)) return 3;
  if (FN(_observer_init)(&state, q, dq) != 0) return 4;
  steps = (long)head[0];
  for (k = 0; k < steps; ++k) {
    if (!read_doubles(in, q, NDOF) || !read_doubles(in, dq, NDOF) || !read_doubles(in, tau, NDOF)) return 5;
    out[2 * NDOF] = FN(_observer_step)(&state, q, dq, tau, head[1], K_O, out, out + NDOF);
    fwrite(out, sizeof(double), 2 * NDOF + 1, res);
  }
  fclose(in);
  fclose(res);
  return 0;
}
