// One program for benchmarks/bench_hvg.py: the printed C of H, V, G (glue.c, its own
// translation unit, no LTO) and Pinocchio C++ side by side, interleaved in every pass.
//
//   bench_hvg MODEL.txt STATES.bin REPEATS
//
// MODEL.txt: see pin_model.hpp; STATES.bin: states.h.  Timed per state (best of REPEATS
// passes over all states; in each pass the three candidates one after another):
//   rs_hvg(q, qd, qdd, H, V, G)                       what a controller calls
//   crba + nonLinearEffects                          H and V + G (the fair pair)
//   crba + nonLinearEffects + computeGeneralizedGravity   H, V + G and G (V and G apart)
// Then, untimed, over every state: the largest error of the printed H against crba (its
// upper triangle mirrored), V against nonLinearEffects - computeGeneralizedGravity and G
// against computeGeneralizedGravity, each divided by the largest |entry| of Pinocchio's
// quantity over all states.  Prints JSON.
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include "pin_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

extern "C" {
#include "states.h"
void rs_hvg(const double *q, const double *qd, const double *qdd, double *H, double *V,
            double *G);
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
    std::vector<double> H((size_t)n * n), V(n), G(n);
    double sink = 0.0;
    double best[3] = {1e300, 1e300, 1e300};
    for (int r = 0; r < repeats; ++r) {
        double t[4];
        t[0] = now_ns();
        for (int k = 0; k < s.N; ++k) {
            rs_hvg(s.q + (size_t)k * n, s.qd + (size_t)k * n, 0, H.data(), V.data(), G.data());
            sink += H[n - 1] + V[n - 1] + G[n - 1];
        }
        t[1] = now_ns();
        for (int k = 0; k < s.N; ++k) {
            CMap q(s.q + (size_t)k * n, n), v(s.qd + (size_t)k * n, n);
            crba(model, data, q);
            nonLinearEffects(model, data, q, v);
            sink += data.M(0, n - 1) + data.nle[n - 1];
        }
        t[2] = now_ns();
        for (int k = 0; k < s.N; ++k) {
            CMap q(s.q + (size_t)k * n, n), v(s.qd + (size_t)k * n, n);
            crba(model, data, q);
            nonLinearEffects(model, data, q, v);
            computeGeneralizedGravity(model, data, q);
            sink += data.M(0, n - 1) + data.nle[n - 1] + data.g[n - 1];
        }
        t[3] = now_ns();
        for (int j = 0; j < 3; ++j)
            if ((t[j + 1] - t[j]) / s.N < best[j]) best[j] = (t[j + 1] - t[j]) / s.N;
    }
    // the check over every state
    double err[3] = {0, 0, 0}, scale[3] = {0, 0, 0};
    for (int k = 0; k < s.N; ++k) {
        CMap q(s.q + (size_t)k * n, n), v(s.qd + (size_t)k * n, n);
        rs_hvg(s.q + (size_t)k * n, s.qd + (size_t)k * n, 0, H.data(), V.data(), G.data());
        crba(model, data, q);
        Eigen::MatrixXd M = data.M;
        M.triangularView<Eigen::StrictlyLower>() = M.transpose().triangularView<Eigen::StrictlyLower>();
        Eigen::VectorXd nle = nonLinearEffects(model, data, q, v);
        Eigen::VectorXd g = computeGeneralizedGravity(model, data, q);
        Eigen::VectorXd vel = nle - g;
        for (int i = 0; i < n; ++i) {
            for (int j = 0; j < n; ++j) {
                err[0] = std::max(err[0], std::fabs(H[(size_t)i * n + j] - M(i, j)));
                scale[0] = std::max(scale[0], std::fabs(M(i, j)));
            }
            err[1] = std::max(err[1], std::fabs(V[i] - vel[i]));
            scale[1] = std::max(scale[1], std::fabs(vel[i]));
            err[2] = std::max(err[2], std::fabs(G[i] - g[i]));
            scale[2] = std::max(scale[2], std::fabs(g[i]));
        }
    }
    std::printf("{\"ns_rs_hvg\": %.3f, \"ns_crba_nle\": %.3f, \"ns_crba_nle_gravity\": %.3f, "
                "\"rel_err_H\": %.3e, \"rel_err_V\": %.3e, \"rel_err_G\": %.3e, "
                "\"states\": %d, \"repeats\": %d, \"sink\": %.6g}\n",
                best[0], best[1], best[2], err[0] / std::max(scale[0], 1e-300),
                err[1] / std::max(scale[1], 1e-300), err[2] / std::max(scale[2], 1e-300),
                s.N, repeats, sink);
    return 0;
}
