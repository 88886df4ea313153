/* Two robots' controllers linked into one program. */
#include <math.h>
#include <stdio.h>
#include "planar6.h"
#include "lwr7.h"

int main(void) {
  double Ka[36], Da[36], Kb[49], Db[49], qa[6] = {0, 0.7, -0.7, -0.7, -0.7, -0.7}, za[6] = {0}, ta[6];
  double qb[7] = {-0.73, 0.63, -0.07, 1.26, 0.22, -0.98, -1.62}, zb[7] = {0}, tb[7];
  int sa, sb;
  planar6_default_gains(Ka, Da);
  lwr7_default_gains(Kb, Db);
  sa = planar6_fnd(qa, za, za, za, za, za, za, 0.0, Ka, Da, ta);
  sb = lwr7_fnd(qb, zb, zb, zb, zb, zb, zb, 0.0, Kb, Db, tb);
  printf("planar6 status %d tau0 %g, lwr7 status %d tau0 %g\n", sa, ta[0], sb, tb[0]);
  return (sa == 0 && sb == 0 && isfinite(ta[0]) && isfinite(tb[0])) ? 0 : 1;
}
