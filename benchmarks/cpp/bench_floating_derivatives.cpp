// One program for benchmarks/bench_floating_derivatives.py: the printed C of a free-flyer
// robot's derivatives (glue.c, its own translation unit) and Pinocchio C++ side by side,
// interleaved in every pass.
//
//   bench_floating_derivatives MODEL.txt STATES.bin REPEATS
//
// MODEL.txt: as bench_floating.cpp's (floating_model.hpp).  STATES.bin: int32 N, nq, nv, then
// N·nq q (unit quaternions), N·nv v, N·nv a, N·nv tau (float64).  Timed per state (best of
// REPEATS passes over all states):
//   rs_dp(q, v, a, dP_dq, dP_dqd)                 vs  computeRNEADerivatives(model, data, q, v, a)
//   rs_dfd(q, v, tau, FD, dFD_dq, dFD_dqd, dFD_dtau) vs  computeABADerivatives(model, data, q, v, tau)
// Prints JSON with the ns figures and, at state 0, both sides' results (row-major).
#include <pinocchio/algorithm/aba-derivatives.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>

#include <chrono>
#include <vector>

#include "floating_model.hpp"

extern "C" {
void rs_dp(const double *q, const double *qd, const double *qdd, double *dP_dq, double *dP_dqd);
void rs_dfd(const double *q, const double *qd, const double *qdd, double *FD, double *dFD_dq,
            double *dFD_dqd, double *dFD_dtau);
}

using namespace pinocchio;
typedef Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> RowMat;

static double now_ns()
{
    return (double)std::chrono::duration_cast<std::chrono::nanoseconds>(
        std::chrono::steady_clock::now().time_since_epoch()).count();
}

static void print_array(const char *name, const double *a, size_t n, int last)
{
    std::printf("\"%s\": [", name);
    for (size_t i = 0; i < n; ++i) std::printf("%s%.17g", i ? ", " : "", a[i]);
    std::printf("]%s\n", last ? "" : ",");
}

int main(int argc, char **argv)
{
    if (argc != 4) { std::fprintf(stderr, "usage: %s MODEL.txt STATES.bin REPEATS\n", argv[0]); return 2; }
    Model model = build_floating_model(argv[1]);
    Data data(model);
    std::ifstream in(argv[2], std::ios::binary);
    int hdr[3];
    in.read((char *)hdr, sizeof hdr);
    const int N = hdr[0], nq = hdr[1], nv = hdr[2];
    if (nq != model.nq || nv != model.nv) { std::fprintf(stderr, "nq/nv mismatch\n"); return 2; }
    std::vector<double> Q((size_t)N * nq), V((size_t)N * nv), A((size_t)N * nv), T((size_t)N * nv);
    in.read((char *)Q.data(), Q.size() * 8);
    in.read((char *)V.data(), V.size() * 8);
    in.read((char *)A.data(), A.size() * 8);
    in.read((char *)T.data(), T.size() * 8);
    if (!in) { std::fprintf(stderr, "%s: short\n", argv[2]); return 2; }
    const int repeats = std::atoi(argv[3]);
    typedef Eigen::Map<const Eigen::VectorXd> CMap;
    const size_t m = (size_t)nv * nv;
    std::vector<double> out(4 * m + nv);
    double sink = 0.0;
    double best[4] = {1e300, 1e300, 1e300, 1e300};
    for (int r = 0; r < repeats; ++r) {
        double t[5];
        t[0] = now_ns();
        for (int k = 0; k < N; ++k) {
            rs_dp(&Q[(size_t)k * nq], &V[(size_t)k * nv], &A[(size_t)k * nv], out.data(),
                  out.data() + m);
            sink += out[2 * m - 1];
        }
        t[1] = now_ns();
        for (int k = 0; k < N; ++k) {
            CMap q(&Q[(size_t)k * nq], nq), v(&V[(size_t)k * nv], nv), a(&A[(size_t)k * nv], nv);
            computeRNEADerivatives(model, data, q, v, a);
            sink += data.dtau_dq(nv - 1, nv - 1) + data.dtau_dv(nv - 1, nv - 1);
        }
        t[2] = now_ns();
        for (int k = 0; k < N; ++k) {
            rs_dfd(&Q[(size_t)k * nq], &V[(size_t)k * nv], &T[(size_t)k * nv], out.data(),
                   out.data() + nv, out.data() + nv + m, out.data() + nv + 2 * m);
            sink += out[nv + 3 * m - 1];
        }
        t[3] = now_ns();
        for (int k = 0; k < N; ++k) {
            CMap q(&Q[(size_t)k * nq], nq), v(&V[(size_t)k * nv], nv), tau(&T[(size_t)k * nv], nv);
            computeABADerivatives(model, data, q, v, tau);
            sink += data.ddq_dq(nv - 1, nv - 1) + data.ddq_dv(nv - 1, nv - 1) + data.Minv(0, nv - 1);
        }
        t[4] = now_ns();
        for (int j = 0; j < 4; ++j)
            if ((t[j + 1] - t[j]) / N < best[j]) best[j] = (t[j + 1] - t[j]) / N;
    }
    std::printf("{\"ns_rs_dp\": %.3f, \"ns_rnea_derivatives\": %.3f, \"ns_rs_dfd\": %.3f, "
                "\"ns_aba_derivatives\": %.3f, \"states\": %d, \"repeats\": %d, \"sink\": %.6g,\n",
                best[0], best[1], best[2], best[3], N, repeats, sink);
    CMap q(&Q[0], nq), v(&V[0], nv), a(&A[0], nv), tau(&T[0], nv);
    rs_dp(&Q[0], &V[0], &A[0], out.data(), out.data() + m);
    print_array("dP_dq", out.data(), m, 0);
    print_array("dP_dqd", out.data() + m, m, 0);
    rs_dfd(&Q[0], &V[0], &T[0], out.data(), out.data() + nv, out.data() + nv + m,
           out.data() + nv + 2 * m);
    print_array("FD", out.data(), nv, 0);
    print_array("dFD_dq", out.data() + nv, m, 0);
    print_array("dFD_dqd", out.data() + nv + m, m, 0);
    print_array("dFD_dtau", out.data() + nv + 2 * m, m, 0);
    computeRNEADerivatives(model, data, q, v, a);
    RowMat dq = data.dtau_dq, dv = data.dtau_dv;
    print_array("dtau_dq", dq.data(), m, 0);
    print_array("dtau_dv", dv.data(), m, 0);
    computeABADerivatives(model, data, q, v, tau);
    data.Minv.triangularView<Eigen::StrictlyLower>() = data.Minv.transpose().triangularView<Eigen::StrictlyLower>();
    RowMat ddq = data.ddq, aq = data.ddq_dq, av = data.ddq_dv, mi = data.Minv;
    print_array("ddq", ddq.data(), nv, 0);
    print_array("ddq_dq", aq.data(), m, 0);
    print_array("ddq_dv", av.data(), m, 0);
    print_array("Minv", mi.data(), m, 1);
    std::printf("}\n");
    return 0;
}
