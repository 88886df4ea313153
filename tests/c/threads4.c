/* fnd, the momentum observer and the DAQP QP called from THREADS threads at once, each thread with its
   own observer state and QP workspace, `calls` calls of each per thread: every output and status equals the
   serial run's bit for bit. The inputs cycle through STATES samples; each cycle restarts the observer and
   cold-starts the QP, so call k of any thread must reproduce serial call k mod STATES.
   -DSHARE_WORKSPACE makes all threads use one QP workspace (a data race, for checking the sanitizer).
   usage: threads4 [calls per thread and function] */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include ROBOT_HEADER
#include QP_HEADER

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define FN(name) CAT(ROBOT, name)
#define OBSERVER_STATE CAT(ROBOT_UPPER, _observer_state)
#define WORKSPACE CAT(ROBOT, _qp_workspace)
#define THREADS 4
#define STATES 500

typedef struct {
  double tau[STATES][NDOF], obs_tau[STATES][NDOF], obs_F[STATES][NDOF], qp_tau[STATES][NDOF];
  int status[STATES], obs_status[STATES], qp_status[STATES], qp_iter[STATES];
} Outputs;

static double Q[STATES][NDOF], DQ[STATES][NDOF], XD[STATES][NDOF], LO[STATES][NDOF], HI[STATES][NDOF];
static double K[NDOF * NDOF], D[NDOF * NDOF], K_O[NDOF], ZERO[NDOF];
static Outputs SERIAL;
static WORKSPACE WORK[THREADS + 1];
static long CALLS;

typedef struct {
  int id;
  long mismatches;
} Job;

/* Sample j of a cycle into out (slot j); the observer uses the torque this cycle computed at j - 1. */
static void sample(int j, OBSERVER_STATE* obs, WORKSPACE* w, Outputs* out) {
  int exitflag;
  out->status[j] = FN(_fnd)(Q[j], DQ[j], XD[j], ZERO, ZERO, ZERO, ZERO, 0.0, K, D, out->tau[j]);
  if (j == 0) {
    out->obs_status[0] = FN(_observer_init)(obs, Q[0], DQ[0]);
    memset(out->obs_tau[0], 0, sizeof out->obs_tau[0]);
    memset(out->obs_F[0], 0, sizeof out->obs_F[0]);
    FN(_qp_reset)(w);
  } else {
    out->obs_status[j] = FN(_observer_step)(obs, Q[j], DQ[j], out->tau[j - 1], 1e-3, K_O, out->obs_tau[j],
                                            out->obs_F[j]);
  }
  FN(_fnd_qp)(w, Q[j], DQ[j], XD[j], ZERO, ZERO, ZERO, ZERO, 0.0, K, D, LO[j], HI[j], out->qp_tau[j],
              &out->qp_status[j]);
  FN(_qp_last_info)(w, &out->qp_iter[j], &exitflag);
}

static int same(const Outputs* a, const Outputs* b, int j) {
  return !memcmp(a->tau[j], b->tau[j], sizeof a->tau[j]) &&
         !memcmp(a->obs_tau[j], b->obs_tau[j], sizeof a->obs_tau[j]) &&
         !memcmp(a->obs_F[j], b->obs_F[j], sizeof a->obs_F[j]) &&
         !memcmp(a->qp_tau[j], b->qp_tau[j], sizeof a->qp_tau[j]) && a->status[j] == b->status[j] &&
         a->obs_status[j] == b->obs_status[j] && a->qp_status[j] == b->qp_status[j] && a->qp_iter[j] == b->qp_iter[j];
}

static void* worker(void* arg) {
  Job* job = (Job*)arg;
  Outputs* out = (Outputs*)malloc(sizeof(Outputs));
  OBSERVER_STATE obs;
  long k;
  if (!out) { job->mismatches = -1; return 0; }
  for (k = 0; k < CALLS; ++k) {
    int j = (int)(k % STATES);
#ifdef SHARE_WORKSPACE
    sample(j, &obs, &WORK[0], out);
#else
    sample(j, &obs, &WORK[job->id], out);
#endif
    if (!same(out, &SERIAL, j)) ++job->mismatches;
  }
  free(out);
  return 0;
}

int main(int argc, char** argv) {
  static const double q0[NDOF] = Q0_INIT;
  double x[NDOF], J[NDOF * NDOF], Jdot_dq[NDOF], law[NDOF];
  unsigned s = 1u;
  int j, i, active = 0, bad_status = 0;
  long total = 0;
  pthread_t t[THREADS];
  Job jobs[THREADS];
  OBSERVER_STATE obs;
  CALLS = argc > 1 ? atol(argv[1]) : 100000;
  FN(_default_gains)(K, D);
  for (i = 0; i < NDOF; ++i) K_O[i] = 20.0 + i;
  for (j = 0; j < STATES; ++j) {
    for (i = 0; i < NDOF; ++i) {
      s = 1664525u * s + 1013904223u; Q[j][i] = q0[i] + 0.6 * ((s >> 8) / 16777216.0 - 0.5);
      s = 1664525u * s + 1013904223u; DQ[j][i] = (s >> 8) / 16777216.0 - 0.5;
    }
    FN(_tasks)(Q[j], DQ[j], x, J, Jdot_dq);
    for (i = 0; i < NDOF; ++i) {
      s = 1664525u * s + 1013904223u;
      XD[j][i] = x[i] + 0.2 * ((s >> 8) / 16777216.0 - 0.5);
    }
    FN(_fnd)(Q[j], DQ[j], XD[j], ZERO, ZERO, ZERO, ZERO, 0.0, K, D, law);
    for (i = 0; i < NDOF; ++i) {
      s = 1664525u * s + 1013904223u;
      HI[j][i] = (0.3 + 0.6 * ((s >> 8) / 16777216.0)) * (law[i] < 0 ? -law[i] : law[i]) + 0.1;
      LO[j][i] = -HI[j][i];
    }
  }
  for (j = 0; j <= THREADS; ++j) FN(_qp_init)(&WORK[j]);
  for (j = 0; j < STATES; ++j) sample(j, &obs, &WORK[THREADS], &SERIAL);
  for (j = 0; j < STATES; ++j) {
    bad_status += SERIAL.status[j] != 0 || SERIAL.obs_status[j] != 0 || SERIAL.qp_status[j] != 0;
    for (i = 0; i < NDOF; ++i) active += SERIAL.qp_tau[j][i] == HI[j][i] || SERIAL.qp_tau[j][i] == LO[j][i];
  }
  for (j = 0; j < THREADS; ++j) {
    jobs[j].id = j;
    jobs[j].mismatches = 0;
    pthread_create(&t[j], 0, worker, &jobs[j]);
  }
  for (j = 0; j < THREADS; ++j) {
    pthread_join(t[j], 0);
    total += jobs[j].mismatches < 0 ? CALLS : jobs[j].mismatches;
  }
  printf("%d threads x %ld calls each of fnd, observer, fnd_qp; %d states, %d non-zero statuses, %d bounds hit; "
         "%ld mismatches\n", THREADS, CALLS, STATES, bad_status, active, total);
  return total == 0 ? 0 : 1;
}
