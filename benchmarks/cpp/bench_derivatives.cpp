// One program for benchmarks/bench_derivatives.py: the printed C derivatives (glue.c, its own
// translation unit) and Pinocchio C++'s analytic derivatives side by side, interleaved in
// every pass.
//
//   bench_derivatives MODEL.txt STATES.bin STATES_TAU.bin REPEATS
//
// MODEL.txt: see pin_model.hpp; STATES.bin: states.h (q, qd, qdd); STATES_TAU.bin: the same
// q, qd with tau in the qdd slot.  Timed per state (best of REPEATS passes over all states):
//   rs_dp(q, qd, qdd, dP_dq, dP_dqd)              vs  computeRNEADerivatives(model, data, q, qd, qdd)
//   rs_dfd(q, qd, tau, FD, dFD_dq, dFD_dqd, dFD_dtau)  vs  computeABADerivatives(model, data, q, qd, tau)
// Prints JSON with the ns figures and, at state 0, both sides' results for the cross-check
// (row-major; Minv completed from its upper triangle).
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba-derivatives.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>

#include "pin_model.hpp"

#include <cstdio>
#include <vector>

extern "C" {
#include "states.h"
void rs_dp(const double *q, const double *qd, const double *qdd, double *dP_dq, double *dP_dqd);
void rs_dfd(const double *q, const double *qd, const double *qdd, double *FD, double *dFD_dq,
            double *dFD_dqd, double *dFD_dtau);
}

using namespace pinocchio;
typedef Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> RowMat;

int main(int argc, char **argv)
{
    if (argc < 5) {
        std::fprintf(stderr, "usage: %s MODEL.txt STATES.bin STATES_TAU.bin REPEATS\n", argv[0]);
        return 2;
    }
    Model model = build(argv[1]);
    Data data(model);
    bench_states s, st;
    if (read_states(argv[2], &s) != 0 || read_states(argv[3], &st) != 0) {
        std::fprintf(stderr, "cannot read the states\n");
        return 2;
    }
    const int repeats = std::atoi(argv[4]);
    const int n = s.n;
    if (model.nq != n || model.nv != n) { std::fprintf(stderr, "nq %d != n %d\n", (int)model.nq, n); return 2; }
    typedef Eigen::Map<const Eigen::VectorXd> CMap;
    const size_t nn = (size_t)n * n;
    std::vector<double> a(nn), b(nn), c(nn), d(nn), fd(n);
    double sink = 0.0;
    double best[4] = {1e300, 1e300, 1e300, 1e300};
    for (int r = 0; r < repeats; ++r) {
        double t[5];
        t[0] = now_ns();
        for (int k = 0; k < s.N; ++k) {
            rs_dp(s.q + (size_t)k * n, s.qd + (size_t)k * n, s.qdd + (size_t)k * n, a.data(), b.data());
            sink += a[nn - 1] + b[nn - 1];
        }
        t[1] = now_ns();
        for (int k = 0; k < s.N; ++k) {
            CMap q(s.q + (size_t)k * n, n), v(s.qd + (size_t)k * n, n), qdd(s.qdd + (size_t)k * n, n);
            computeRNEADerivatives(model, data, q, v, qdd);
            sink += data.dtau_dq(n - 1, n - 1) + data.dtau_dv(n - 1, n - 1);
        }
        t[2] = now_ns();
        for (int k = 0; k < st.N; ++k) {
            rs_dfd(st.q + (size_t)k * n, st.qd + (size_t)k * n, st.qdd + (size_t)k * n, fd.data(),
                   a.data(), b.data(), c.data());
            sink += a[nn - 1] + b[nn - 1] + c[nn - 1];
        }
        t[3] = now_ns();
        for (int k = 0; k < st.N; ++k) {
            CMap q(st.q + (size_t)k * n, n), v(st.qd + (size_t)k * n, n), tau(st.qdd + (size_t)k * n, n);
            computeABADerivatives(model, data, q, v, tau);
            sink += data.ddq_dq(n - 1, n - 1) + data.ddq_dv(n - 1, n - 1) + data.Minv(0, n - 1);
        }
        t[4] = now_ns();
        for (int j = 0; j < 4; ++j)
            if ((t[j + 1] - t[j]) / s.N < best[j]) best[j] = (t[j + 1] - t[j]) / s.N;
    }
    std::printf("{\"ns_rs_dp\": %.3f, \"ns_rnea_derivatives\": %.3f, \"ns_rs_dfd\": %.3f, "
                "\"ns_aba_derivatives\": %.3f, \"states\": %d, \"repeats\": %d, \"sink\": %.6g,\n",
                best[0], best[1], best[2], best[3], s.N, repeats, sink);
    rs_dp(s.q, s.qd, s.qdd, a.data(), b.data());
    print_array(stdout, "dP_dq", a.data(), (int)nn, 0);
    print_array(stdout, "dP_dqd", b.data(), (int)nn, 0);
    rs_dfd(st.q, st.qd, st.qdd, fd.data(), a.data(), b.data(), c.data());
    print_array(stdout, "dFD_dq", a.data(), (int)nn, 0);
    print_array(stdout, "dFD_dqd", b.data(), (int)nn, 0);
    print_array(stdout, "dFD_dtau", c.data(), (int)nn, 0);
    CMap q(s.q, n), v(s.qd, n), qdd(s.qdd, n), tau(st.qdd, n);
    computeRNEADerivatives(model, data, q, v, qdd);
    RowMat x = data.dtau_dq, y = data.dtau_dv;
    print_array(stdout, "dtau_dq", x.data(), (int)nn, 0);
    print_array(stdout, "dtau_dv", y.data(), (int)nn, 0);
    computeABADerivatives(model, data, q, v, tau);
    data.Minv.triangularView<Eigen::StrictlyLower>() = data.Minv.transpose().triangularView<Eigen::StrictlyLower>();
    RowMat u = data.ddq_dq, w = data.ddq_dv, m = data.Minv;
    print_array(stdout, "ddq_dq", u.data(), (int)nn, 0);
    print_array(stdout, "ddq_dv", w.data(), (int)nn, 0);
    print_array(stdout, "Minv", m.data(), (int)nn, 1);
    std::printf("}\n");
    return 0;
}
