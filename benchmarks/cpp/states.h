/* Shared by the benchmark drivers: read the states file written by bench_eval_speed.py.
 * Binary, little-endian: int32 N, int32 n, then q[N*n], qd[N*n], qdd[N*n] (doubles). */
#ifndef ROBOSYM_BENCH_STATES_H
#define ROBOSYM_BENCH_STATES_H
#include <stdio.h>
#include <stdlib.h>
#include <stdint.h>
#include <time.h>

typedef struct { int N, n; double *q, *qd, *qdd; } bench_states;

static int read_states(const char *path, bench_states *s)
{
    FILE *f = fopen(path, "rb");
    if (!f) return -1;
    int32_t hdr[2];
    if (fread(hdr, sizeof hdr[0], 2, f) != 2) { fclose(f); return -1; }
    s->N = hdr[0]; s->n = hdr[1];
    size_t m = (size_t)s->N * (size_t)s->n;
    s->q = (double *)malloc(m * sizeof(double));
    s->qd = (double *)malloc(m * sizeof(double));
    s->qdd = (double *)malloc(m * sizeof(double));
    if (fread(s->q, sizeof(double), m, f) != m || fread(s->qd, sizeof(double), m, f) != m
        || fread(s->qdd, sizeof(double), m, f) != m) { fclose(f); return -1; }
    fclose(f);
    return 0;
}

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static void print_array(FILE *out, const char *name, const double *a, int m, int last)
{
    fprintf(out, "\"%s\": [", name);
    for (int i = 0; i < m; ++i) fprintf(out, "%s%.17g", i ? ", " : "", a[i]);
    fprintf(out, "]%s\n", last ? "" : ",");
}
#endif
