/* C driver of benchmarks/casadi_baseline.py: robosym's printed C beside CasADi's generated C.
 *
 *   bench_casadi STATES.bin REPEATS
 *
 * Linked with glue.c (robosym's printed functions wrapped in a fixed signature, written by
 * casadi_baseline.py) and casadi_gen.c (CasADi's CodeGenerator output: ca_p = RNEA,
 * ca_hg = CRBA + gravity).  Each pass times the four functions one after the other over all
 * states (interleaved, the machine is shared); ns per state = best pass / N.  Prints JSON
 * with the outputs at state 0 for the cross-check.
 */
#include <string.h>
#include "states.h"

#ifndef casadi_int
#define casadi_int long long int
#endif

void rs_p(const double *q, const double *qd, const double *qdd, double *P);
void rs_hg(const double *q, const double *qd, const double *qdd, double *H, double *G);
int ca_p(const double **arg, double **res, casadi_int *iw, double *w, int mem);
int ca_hg(const double **arg, double **res, casadi_int *iw, double *w, int mem);
int ca_p_work(casadi_int *sz_arg, casadi_int *sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int ca_hg_work(casadi_int *sz_arg, casadi_int *sz_res, casadi_int *sz_iw, casadi_int *sz_w);

typedef struct { const double **arg; double **res; casadi_int *iw; double *w; } ca_mem;

static ca_mem ca_alloc(int (*work)(casadi_int *, casadi_int *, casadi_int *, casadi_int *))
{
    casadi_int na, nr, ni, nw;
    work(&na, &nr, &ni, &nw);
    ca_mem m;
    m.arg = calloc((size_t)(na > 3 ? na : 3), sizeof(double *));
    m.res = calloc((size_t)(nr > 2 ? nr : 2), sizeof(double *));
    m.iw = calloc((size_t)(ni > 1 ? ni : 1), sizeof(casadi_int));
    m.w = calloc((size_t)(nw > 1 ? nw : 1), sizeof(double));
    return m;
}

int main(int argc, char **argv)
{
    if (argc < 3) { fprintf(stderr, "usage: %s STATES.bin REPEATS\n", argv[0]); return 2; }
    bench_states s;
    if (read_states(argv[1], &s) != 0) { fprintf(stderr, "cannot read %s\n", argv[1]); return 2; }
    const int repeats = atoi(argv[2]);
    const int n = s.n;
    double *H = calloc((size_t)n * n, sizeof(double)), *G = calloc((size_t)n, sizeof(double));
    double *P = calloc((size_t)n, sizeof(double));
    double *cH = calloc((size_t)n * n, sizeof(double)), *cG = calloc((size_t)n, sizeof(double));
    double *cP = calloc((size_t)n, sizeof(double));
    ca_mem mp = ca_alloc(ca_p_work), mh = ca_alloc(ca_hg_work);
    double best[4] = {1e300, 1e300, 1e300, 1e300}, sink = 0.0;
    for (int r = 0; r < repeats; ++r) {
        double t[5];
        t[0] = now_ns();
        for (int k = 0; k < s.N; ++k) {
            size_t o = (size_t)k * n;
            rs_p(s.q + o, s.qd + o, s.qdd + o, P);
            sink += P[n - 1];
        }
        t[1] = now_ns();
        for (int k = 0; k < s.N; ++k) {
            size_t o = (size_t)k * n;
            mp.arg[0] = s.q + o; mp.arg[1] = s.qd + o; mp.arg[2] = s.qdd + o; mp.res[0] = cP;
            ca_p(mp.arg, mp.res, mp.iw, mp.w, 0);
            sink += cP[n - 1];
        }
        t[2] = now_ns();
        for (int k = 0; k < s.N; ++k) {
            size_t o = (size_t)k * n;
            rs_hg(s.q + o, s.qd + o, s.qdd + o, H, G);
            sink += H[n - 1] + G[n - 1];
        }
        t[3] = now_ns();
        for (int k = 0; k < s.N; ++k) {
            size_t o = (size_t)k * n;
            mh.arg[0] = s.q + o; mh.res[0] = cH; mh.res[1] = cG;
            ca_hg(mh.arg, mh.res, mh.iw, mh.w, 0);
            sink += cH[n - 1] + cG[n - 1];
        }
        t[4] = now_ns();
        for (int j = 0; j < 4; ++j)
            if ((t[j + 1] - t[j]) / s.N < best[j]) best[j] = (t[j + 1] - t[j]) / s.N;
    }
    memset(H, 0, sizeof(double) * n * n); memset(G, 0, sizeof(double) * n);
    memset(P, 0, sizeof(double) * n);
    rs_p(s.q, s.qd, s.qdd, P);
    rs_hg(s.q, s.qd, s.qdd, H, G);
    mp.arg[0] = s.q; mp.arg[1] = s.qd; mp.arg[2] = s.qdd; mp.res[0] = cP;
    ca_p(mp.arg, mp.res, mp.iw, mp.w, 0);
    mh.arg[0] = s.q; mh.res[0] = cH; mh.res[1] = cG;
    ca_hg(mh.arg, mh.res, mh.iw, mh.w, 0);
    printf("{\"ns_rs_p\": %.3f, \"ns_ca_p\": %.3f, \"ns_rs_hg\": %.3f, \"ns_ca_hg\": %.3f, "
           "\"states\": %d, \"repeats\": %d, \"sink\": %.6g,\n",
           best[0], best[1], best[2], best[3], s.N, repeats, sink);
    print_array(stdout, "rs_P", P, n, 0);
    print_array(stdout, "rs_H", H, n * n, 0);
    print_array(stdout, "rs_G", G, n, 0);
    print_array(stdout, "ca_P", cP, n, 0);
    print_array(stdout, "ca_H", cH, n * n, 0);
    print_array(stdout, "ca_G", cG, n, 1);
    printf("}\n");
    return 0;
}
