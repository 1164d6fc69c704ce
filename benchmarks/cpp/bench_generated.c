/* C driver for the code printed by `robosym print --lang c` (benchmarks/bench_eval_speed.py).
 *
 *   bench_generated STATES.bin REPEATS
 *
 * Linked with a glue file written by bench_eval_speed.py that includes the printed
 * functions and wraps them in a fixed signature (the printed ones take only the arrays
 * they use):
 *   void rs_hcg(q, qd, qdd, H, C, G);   -- the function printed with --quantity H,C,G
 *   void rs_p(q, qd, qdd, P);           -- the function printed with --quantity P
 * Prints JSON: ns per state (best of REPEATS passes over all states) of each, and the
 * outputs at state 0 for the cross-check with Pinocchio.
 */
#include <string.h>
#include "states.h"

void rs_hcg(const double *q, const double *qd, const double *qdd, double *H, double *C,
            double *G);
void rs_p(const double *q, const double *qd, const double *qdd, double *P);

int main(int argc, char **argv)
{
    if (argc < 3) { fprintf(stderr, "usage: %s STATES.bin REPEATS\n", argv[0]); return 2; }
    bench_states s;
    if (read_states(argv[1], &s) != 0) { fprintf(stderr, "cannot read %s\n", argv[1]); return 2; }
    const int repeats = atoi(argv[2]);
    const int n = s.n;
    double *H = calloc((size_t)n * n, sizeof(double));
    double *C = calloc((size_t)n * n * n, sizeof(double));
    double *G = calloc((size_t)n, sizeof(double));
    double *P = calloc((size_t)n, sizeof(double));
    double sink = 0.0, best_hcg = 1e300, best_p = 1e300;
    for (int r = 0; r < repeats; ++r) {
        double t0 = now_ns();
        for (int k = 0; k < s.N; ++k) {
            size_t o = (size_t)k * n;
            rs_hcg(s.q + o, s.qd + o, s.qdd + o, H, C, G);
            sink += H[n - 1] + C[n * n * n - 2] + G[n - 1];
        }
        double t1 = now_ns();
        for (int k = 0; k < s.N; ++k) {
            size_t o = (size_t)k * n;
            rs_p(s.q + o, s.qd + o, s.qdd + o, P);
            sink += P[n - 1];
        }
        double t2 = now_ns();
        if ((t1 - t0) / s.N < best_hcg) best_hcg = (t1 - t0) / s.N;
        if ((t2 - t1) / s.N < best_p) best_p = (t2 - t1) / s.N;
    }
    memset(H, 0, sizeof(double) * n * n);
    memset(C, 0, sizeof(double) * n * n * n);
    memset(G, 0, sizeof(double) * n);
    memset(P, 0, sizeof(double) * n);
    rs_hcg(s.q, s.qd, s.qdd, H, C, G);
    rs_p(s.q, s.qd, s.qdd, P);
    printf("{\"ns_hcg\": %.3f, \"ns_p\": %.3f, \"states\": %d, \"repeats\": %d, \"sink\": %.6g,\n",
           best_hcg, best_p, s.N, repeats, sink);
    print_array(stdout, "H", H, n * n, 0);
    print_array(stdout, "C", C, n * n * n, 0);
    print_array(stdout, "G", G, n, 0);
    print_array(stdout, "P", P, n, 1);
    printf("}\n");
    return 0;
}
