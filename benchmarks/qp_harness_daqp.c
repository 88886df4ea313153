/* DAQP (a dense dual active-set QP solver, github.com/darnstrom/daqp) on the QP data of
   <robot>_qp_fnd_data, for benchmarks/qp_harness.c: x = ddq; simple bounds: the acceleration rows; general
   rows: M ddq in [tau_min - h, tau_max - h]. Set up once (DAQP allocates), then updated per call (H, M, f,
   bounds) and warm started from the previous working set unless `cold`. Compile with the build folder and
   DAQP's csrc/include on the include path, -DROBOT_HEADER='"<robot>.h"' -DROBOT=<robot> -DNDOF=n. */
#include "api.h"
#include "utils.h"
#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#include ROBOT_HEADER
#define QPDATA CAT(ROBOT, _qp_fnd_data)

static DAQPWorkspace dwork;
static DAQPProblem dprob;
static DAQPSettings dset;
static double dH[NDOF * NDOF], df[NDOF], dA[NDOF * NDOF], dbu[2 * NDOF], dbl[2 * NDOF];
static int dsense[2 * NDOF];
static double Px[NDOF * (NDOF + 1) / 2], qv[NDOF], Axv[NDOF * NDOF + NDOF], lv[2 * NDOF], uv[2 * NDOF], hv[NDOF];

static void daqp_fill(void) {
  int i, j, k = 0;
  for (j = 0; j < NDOF; ++j)
    for (i = 0; i <= j; ++i, ++k) { dH[i * NDOF + j] = Px[k]; dH[j * NDOF + i] = Px[k]; }
  for (j = 0; j < NDOF; ++j)
    for (i = 0; i < NDOF; ++i) dA[i * NDOF + j] = Axv[j * (NDOF + 1) + i];
  for (i = 0; i < NDOF; ++i) {
    df[i] = qv[i];
    dbl[i] = lv[NDOF + i]; dbu[i] = uv[NDOF + i];
    dbl[NDOF + i] = lv[i]; dbu[NDOF + i] = uv[i];
  }
}

int daqp_call(const double* r, const double* F, const double* te, const double* K, const double* D,
                     double* tau, int* iters, int first, int cold) {
  DAQPResult res;
  double x[NDOF], lam[2 * NDOF];
  int i, j, flag;
  const double *lo = r + 5 * NDOF, *hi = r + 6 * NDOF;
  QPDATA(r, r + NDOF, r + 2 * NDOF, r + 3 * NDOF, r + 4 * NDOF, F, te, 0.0, K, D, lo, hi, Px, qv, Axv, lv, uv, hv);
  daqp_fill();
  if (first) {
    dprob.n = NDOF; dprob.m = 2 * NDOF; dprob.ms = NDOF;
    dprob.H = dH; dprob.f = df; dprob.A = dA; dprob.bupper = dbu; dprob.blower = dbl; dprob.sense = dsense;
    dprob.break_points = NULL; dprob.nh = 0; dprob.problem_type = 0;
    for (i = 0; i < 2 * NDOF; ++i) dsense[i] = 0;
    daqp_default_settings(&dset);
    dwork.settings = &dset;
    if (setup_daqp(&dprob, &dwork, NULL) < 0) return -100;
  } else {
    int mask = DAQP_UPDATE_Rinv + DAQP_UPDATE_M + DAQP_UPDATE_v + DAQP_UPDATE_d;
    if (cold) {  /* empty working set */
      for (i = 0; i < 2 * NDOF; ++i) dsense[i] = 0;
      mask += DAQP_UPDATE_sense;
    }
    if (daqp_update_ldp(mask, &dwork, &dprob) < 0) return -101;
  }
  res.x = x; res.lam = lam;
  daqp_solve(&res, &dwork);
  flag = res.exitflag;
  *iters = res.iter;
  for (i = 0; i < NDOF; ++i) {
    double t = hv[i];
    for (j = 0; j < NDOF; ++j) t += Axv[j * (NDOF + 1) + i] * x[j];
    tau[i] = t < lo[i] ? lo[i] : (t > hi[i] ? hi[i] : t);
  }
  return flag;
}
