/* One controller called from two threads at once gives bit-identical results to serial calls; so do two
   momentum observers (one state each) stepped over the same samples in two threads. */
#include <pthread.h>
#include <stdio.h>
#include <string.h>
#include ROBOT_HEADER

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define FN(name) CAT(ROBOT, name)
#define OBSERVER_STATE CAT(ROBOT_UPPER, _observer_state)
#define STATES 4000

static double Q[STATES][NDOF], DQ[STATES][NDOF], SERIAL[STATES][NDOF], PARALLEL[STATES][NDOF];
static double K[NDOF * NDOF], D[NDOF * NDOF], XD[NDOF], ZERO[NDOF];
static double OBS_SERIAL[STATES][NDOF], OBS_PARALLEL[2][STATES][NDOF];

static void run(int first, int last, double (*out)[NDOF]) {
  int k;
  for (k = first; k < last; ++k) FN(_fnd)(Q[k], DQ[k], XD, ZERO, ZERO, ZERO, ZERO, 0.0, K, D, out[k]);
}

/* Observer over the samples (Q[k], DQ[k]) with tau = SERIAL[k]; writes tau_ext_hat per sample. */
static void observe(double (*out)[NDOF]) {
  OBSERVER_STATE state;
  double K_O[NDOF], F_hat[NDOF];
  int k, i;
  for (i = 0; i < NDOF; ++i) K_O[i] = 20.0 + i;
  FN(_observer_init)(&state, Q[0], DQ[0]);
  for (k = 1; k < STATES; ++k) FN(_observer_step)(&state, Q[k], DQ[k], SERIAL[k - 1], 1e-3, K_O, out[k], F_hat);
}

static void* worker(void* arg) {
  int half = *(int*)arg;
  int rep;
  for (rep = 0; rep < 20; ++rep) run(half * STATES / 2, (half + 1) * STATES / 2, PARALLEL);
  for (rep = 0; rep < 5; ++rep) observe(OBS_PARALLEL[half]);
  return 0;
}

int main(void) {
  unsigned s = 1u;
  int k, i, halves[2] = {0, 1};
  pthread_t t[2];
  FN(_default_gains)(K, D);
  for (k = 0; k < STATES; ++k)
    for (i = 0; i < NDOF; ++i) {
      s = 1664525u * s + 1013904223u; Q[k][i] = (s >> 8) / 16777216.0 - 0.5;
      s = 1664525u * s + 1013904223u; DQ[k][i] = (s >> 8) / 16777216.0 - 0.5;
    }
  run(0, STATES, SERIAL);
  observe(OBS_SERIAL);
  for (k = 0; k < 2; ++k) pthread_create(&t[k], 0, worker, &halves[k]);
  for (k = 0; k < 2; ++k) pthread_join(t[k], 0);
  if (memcmp(SERIAL, PARALLEL, sizeof SERIAL) != 0) { printf("threads differ from serial\n"); return 1; }
  for (k = 0; k < 2; ++k) {
    if (memcmp(OBS_SERIAL, OBS_PARALLEL[k], sizeof OBS_SERIAL) != 0) { printf("observers differ\n"); return 1; }
  }
  printf("threads identical to serial over %d states\n", STATES);
  return 0;
}
