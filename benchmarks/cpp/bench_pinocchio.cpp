// Pinocchio C++ side of benchmarks/bench_eval_speed.py.
//
//   bench_pinocchio MODEL.txt STATES.bin REPEATS
//
// MODEL.txt: see pin_model.hpp.
//
// Prints JSON: ns per state (best of REPEATS passes over all states) for crba +
// nonLinearEffects and for rnea, and the results at state 0 for the cross-check.
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include "pin_model.hpp"

#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

extern "C" {
#include "states.h"
}

using namespace pinocchio;

int main(int argc, char **argv)
{
    if (argc < 4) { std::fprintf(stderr, "usage: %s MODEL.txt STATES.bin REPEATS\n", argv[0]); return 2; }
    Model model = build(argv[1]);
    Data data(model);
    bench_states s;
    if (read_states(argv[2], &s) != 0) { std::fprintf(stderr, "cannot read %s\n", argv[2]); return 2; }
    const int repeats = std::atoi(argv[3]);
    const int n = s.n;
    if (model.nq != n || model.nv != n) { std::fprintf(stderr, "nq %d != n %d\n", (int)model.nq, n); return 2; }
    typedef Eigen::Map<const Eigen::VectorXd> CMap;

    double sink = 0.0, best_hcg = 1e300, best_p = 1e300;
    for (int r = 0; r < repeats; ++r) {
        double t0 = now_ns();
        for (int k = 0; k < s.N; ++k) {
            CMap q(s.q + (size_t)k * n, n), v(s.qd + (size_t)k * n, n);
            crba(model, data, q);
            nonLinearEffects(model, data, q, v);
            sink += data.M(0, n - 1) + data.nle[n - 1];
        }
        double t1 = now_ns();
        for (int k = 0; k < s.N; ++k) {
            CMap q(s.q + (size_t)k * n, n), v(s.qd + (size_t)k * n, n), a(s.qdd + (size_t)k * n, n);
            rnea(model, data, q, v, a);
            sink += data.tau[n - 1];
        }
        double t2 = now_ns();
        if ((t1 - t0) / s.N < best_hcg) best_hcg = (t1 - t0) / s.N;
        if ((t2 - t1) / s.N < best_p) best_p = (t2 - t1) / s.N;
    }
    // results at state 0
    CMap q(s.q, n), v(s.qd, n), a(s.qdd, n);
    crba(model, data, q);
    Eigen::MatrixXd M = data.M;
    M.triangularView<Eigen::StrictlyLower>() = M.transpose().triangularView<Eigen::StrictlyLower>();
    Eigen::VectorXd nle = nonLinearEffects(model, data, q, v);
    Eigen::VectorXd g = computeGeneralizedGravity(model, data, q);
    Eigen::VectorXd tau = rnea(model, data, q, v, a);
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Mr = M;
    std::printf("{\"ns_crba_nle\": %.3f, \"ns_rnea\": %.3f, \"states\": %d, \"repeats\": %d, \"sink\": %.6g,\n",
                best_hcg, best_p, s.N, repeats, sink);
    print_array(stdout, "H", Mr.data(), n * n, 0);
    print_array(stdout, "nle", nle.data(), n, 0);
    print_array(stdout, "G", g.data(), n, 0);
    print_array(stdout, "P", tau.data(), n, 1);
    std::printf("}\n");
    return 0;
}
