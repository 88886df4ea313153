/* A hash of the bits of the libm functions the generated C calls (sin, cos, atan2, sqrt, exp, expm1, floor)
   over `count` pseudo-random arguments in [-10, 10): equal hashes on two targets mean their libms agree on
   all of them. usage: libm_probe [count] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(int argc, char** argv) {
  static const char* names[7] = {"sin", "cos", "atan2", "sqrt", "exp", "expm1", "floor"};
  unsigned long long s = 88172645463325252ull, h[7] = {0}, b;
  long count = argc > 1 ? atol(argv[1]) : 100000, k;
  int j;
  for (k = 0; k < count; ++k) {
    double u, v, r[7];
    s ^= s << 13; s ^= s >> 7; s ^= s << 17; u = (double)(s >> 11) / 9007199254740992.0 * 20.0 - 10.0;
    s ^= s << 13; s ^= s >> 7; s ^= s << 17; v = (double)(s >> 11) / 9007199254740992.0 * 20.0 - 10.0;
    r[0] = sin(u); r[1] = cos(u); r[2] = atan2(u, v); r[3] = sqrt(fabs(u)); r[4] = exp(u);
    r[5] = expm1(1e-3 * u); r[6] = floor(u * v);
    for (j = 0; j < 7; ++j) {
      memcpy(&b, &r[j], sizeof b);
      h[j] = (h[j] ^ b) * 1099511628211ull;
    }
  }
  for (j = 0; j < 7; ++j) printf("%s %016llx\n", names[j], h[j]);
  return 0;
}
