/* planar6: generalized-momentum observer on top of its CasADi kernels (see planar6_observer.h).
   Work arrays on the caller's stack; the state is the caller's. */
#include "planar6.h"
#include "planar6_observer.h"
#include "planar6_observer_kernels.h"

#define N 6

/* Fails to compile if the struct's size differs from the one in the header and manifest. */
typedef char planar6_observer_state_size_check
    [sizeof(PLANAR6_observer_state) == PLANAR6_OBSERVER_STATE_BYTES ? 1 : -1];

static int observer_finite(const double* v, int count) {
  int i, ok = 1;
  for (i = 0; i < count; ++i) ok &= v[i] - v[i] == 0.0;
  return ok;
}

static void copy(double* to, const double* from, int count) {
  int i;
  for (i = 0; i < count; ++i) to[i] = from[i];
}

int planar6_observer_state_bytes(void) {
  return (int)sizeof(PLANAR6_observer_state);
}

int planar6_observer_init(PLANAR6_observer_state* state, const double q[N], const double dq[N]) {
  const casadi_real* arg[2];
  casadi_real* res[2];
  casadi_int iw[1];
  casadi_real w[47];
  double p[N], beta[N];
  int i;
  if (!(observer_finite(q, N) && observer_finite(dq, N))) return PLANAR6_NONFINITE_INPUT;
  arg[0] = q;
  arg[1] = dq;
  res[0] = p;
  res[1] = beta;
  if (planar6_observer_init_kernel(arg, res, iw, w, 0) != 0 ||
      !(observer_finite(p, N) && observer_finite(beta, N))) {
    return PLANAR6_NUMERICAL;
  }
  copy(state->p, p, N);
  copy(state->beta, beta, N);
  for (i = 0; i < N; ++i) {
    state->tau_ext[i] = 0.0;
    state->F_ext[i] = 0.0;
  }
  state->t = 0.0;
  return PLANAR6_OK;
}

int planar6_observer_step(PLANAR6_observer_state* state, const double q[N], const double dq[N],
                          const double tau[N], double dt, const double K_O[N],
                          double tau_ext_hat[N], double F_ext_hat[N]) {
  const casadi_real* arg[8];
  casadi_real* res[5];
  casadi_int iw[1];
  casadi_real w[51];
  double p[N], beta[N], r[N], F[N], sigma_est;
  int i, gains_ok = 1, status = PLANAR6_OK;
  for (i = 0; i < N; ++i) gains_ok &= K_O[i] >= 0.0;
  if (!(observer_finite(q, N) && observer_finite(dq, N) && observer_finite(tau, N) && observer_finite(&dt, 1) &&
        observer_finite(K_O, N))) {
    status = PLANAR6_NONFINITE_INPUT;
  } else if (!(dt > 0.0) || !gains_ok) {
    status = PLANAR6_BAD_ARGUMENT;
  } else {
    arg[0] = q;
    arg[1] = dq;
    arg[2] = tau;
    arg[3] = &dt;
    arg[4] = K_O;
    arg[5] = state->p;
    arg[6] = state->beta;
    arg[7] = state->tau_ext;
    res[0] = p;
    res[1] = beta;
    res[2] = r;
    res[3] = F;
    res[4] = &sigma_est;
    if (planar6_observer_step_kernel(arg, res, iw, w, 0) != 0 ||
        !(observer_finite(p, N) && observer_finite(beta, N) && observer_finite(r, N))) {
      status = PLANAR6_NUMERICAL;
    } else {
      copy(state->p, p, N);
      copy(state->beta, beta, N);
      copy(state->tau_ext, r, N);
      state->t += dt;
      if (sigma_est >= PLANAR6_SIGMA_MIN && observer_finite(F, N)) {
        copy(state->F_ext, F, N);
      } else {
        status = PLANAR6_SINGULAR;
      }
    }
  }
  copy(tau_ext_hat, state->tau_ext, N);
  copy(F_ext_hat, state->F_ext, N);
  return status;
}
