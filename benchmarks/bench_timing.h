/* Shared by the benchmark harnesses: timing clock, sorting, the states file reader.
   The includer defines REC (doubles per state record) and includes <stdio.h>, <stdlib.h>, <time.h>. */
#ifndef FNDGEN_BENCH_TIMING_H
#define FNDGEN_BENCH_TIMING_H

static int cmp(const void* a, const void* b) {
  double x = *(const double*)a, y = *(const double*)b;
  return (x > y) - (x < y);
}

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return 1e9 * (double)t.tv_sec + (double)t.tv_nsec;
}

/* Reads all complete records of `path`; returns their count (0 on error), *out owns the data. */
static long read_states(const char* path, double** out) {
  FILE* f = fopen(path, "rb");
  long cap = 1024, n = 0;
  double* buf;
  if (!f) return 0;
  buf = malloc(sizeof(double) * REC * (size_t)cap);
  while (buf) {
    if (n == cap) {
      double* bigger = realloc(buf, sizeof(double) * REC * (size_t)(cap *= 2));
      if (!bigger) { free(buf); buf = NULL; break; }
      buf = bigger;
    }
    if (fread(buf + (size_t)n * REC, sizeof(double), REC, f) != REC) break;
    ++n;
  }
  fclose(f);
  if (!buf || n == 0) { free(buf); return 0; }
  *out = buf;
  return n;
}

/* Sort the `calls` per-call times (ns) and print median, p99 and max in µs, then `sink` (keeps the calls alive). */
static void print_quantiles(double* t, int calls, double sink) {
  qsort(t, (size_t)calls, sizeof(double), cmp);
  printf("%.3f %.3f %.3f %g\n", t[calls / 2] / 1e3, t[(int)(0.99 * (calls - 1))] / 1e3, t[calls - 1] / 1e3, sink);
}

#endif
