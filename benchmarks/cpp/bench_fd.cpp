// One program for benchmarks/bench_fd.py: the printed C (glue.c, its own translation unit)
// and Pinocchio C++ side by side, interleaved in every pass.
//
//   bench_fd MODEL.txt STATES.bin REPEATS
//
// MODEL.txt: see pin_model.hpp; STATES.bin: states.h (the qdd slot holds tau).  Timed per
// state (best of REPEATS passes over all states):
//   rs_fd(q, qd, tau, qdd)   vs  aba(model, data, q, qd, tau)
//   rs_cm(q, qd, Cm)         vs  computeCoriolisMatrix(model, data, q, qd)
//   rs_j(q, J)               vs  computeFrameJacobian(model, data, q, frame of the last
//                                joint's body, LOCAL_WORLD_ALIGNED, J)
// Prints JSON with the ns figures and, at state 0, both sides' results for the cross-check.
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include "pin_model.hpp"

#include <cstdio>
#include <vector>

extern "C" {
#include "states.h"
void rs_fd(const double *q, const double *qd, const double *qdd, double *FD);
void rs_cm(const double *q, const double *qd, const double *qdd, double *Cm);
void rs_j(const double *q, const double *qd, const double *qdd, double *J);
}

using namespace pinocchio;

int main(int argc, char **argv)
{
    if (argc < 4) { std::fprintf(stderr, "usage: %s MODEL.txt STATES.bin REPEATS\n", argv[0]); return 2; }
    Model model = build(argv[1]);
    const JointIndex last = (JointIndex)(model.njoints - 1);
    const FrameIndex fid = model.addFrame(Frame("last_body", last, (FrameIndex)0, SE3::Identity(), OP_FRAME));
    Data data(model);
    bench_states s;
    if (read_states(argv[2], &s) != 0) { std::fprintf(stderr, "cannot read %s\n", argv[2]); return 2; }
    const int repeats = std::atoi(argv[3]);
    const int n = s.n;
    if (model.nq != n || model.nv != n) { std::fprintf(stderr, "nq %d != n %d\n", (int)model.nq, n); return 2; }
    typedef Eigen::Map<const Eigen::VectorXd> CMap;
    std::vector<double> out((size_t)6 * n + (size_t)n * n);
    Data::Matrix6x J(6, n);
    J.setZero();
    double sink = 0.0;
    double best[6] = {1e300, 1e300, 1e300, 1e300, 1e300, 1e300};
    for (int r = 0; r < repeats; ++r) {
        double t[7];
        t[0] = now_ns();
        for (int k = 0; k < s.N; ++k) {
            rs_fd(s.q + (size_t)k * n, s.qd + (size_t)k * n, s.qdd + (size_t)k * n, out.data());
            sink += out[n - 1];
        }
        t[1] = now_ns();
        for (int k = 0; k < s.N; ++k) {
            CMap q(s.q + (size_t)k * n, n), v(s.qd + (size_t)k * n, n), tau(s.qdd + (size_t)k * n, n);
            aba(model, data, q, v, tau);
            sink += data.ddq[n - 1];
        }
        t[2] = now_ns();
        for (int k = 0; k < s.N; ++k) {
            rs_cm(s.q + (size_t)k * n, s.qd + (size_t)k * n, 0, out.data());
            sink += out[n * n - 1];
        }
        t[3] = now_ns();
        for (int k = 0; k < s.N; ++k) {
            CMap q(s.q + (size_t)k * n, n), v(s.qd + (size_t)k * n, n);
            computeCoriolisMatrix(model, data, q, v);
            sink += data.C(n - 1, n - 1);
        }
        t[4] = now_ns();
        for (int k = 0; k < s.N; ++k) {
            rs_j(s.q + (size_t)k * n, 0, 0, out.data());
            sink += out[6 * n - 1];
        }
        t[5] = now_ns();
        for (int k = 0; k < s.N; ++k) {
            CMap q(s.q + (size_t)k * n, n);
            computeFrameJacobian(model, data, q, fid, LOCAL_WORLD_ALIGNED, J);
            sink += J(5, n - 1);
        }
        t[6] = now_ns();
        for (int j = 0; j < 6; ++j)
            if ((t[j + 1] - t[j]) / s.N < best[j]) best[j] = (t[j + 1] - t[j]) / s.N;
    }
    CMap q(s.q, n), v(s.qd, n), tau(s.qdd, n);
    std::printf("{\"ns_rs_fd\": %.3f, \"ns_aba\": %.3f, \"ns_rs_cm\": %.3f, \"ns_coriolis\": %.3f, "
                "\"ns_rs_j\": %.3f, \"ns_frame_jacobian\": %.3f, \"states\": %d, \"repeats\": %d, "
                "\"sink\": %.6g,\n", best[0], best[1], best[2], best[3], best[4], best[5], s.N,
                repeats, sink);
    std::vector<double> fd(n), cm((size_t)n * n), jj((size_t)6 * n);
    rs_fd(s.q, s.qd, s.qdd, fd.data());
    rs_cm(s.q, s.qd, 0, cm.data());
    rs_j(s.q, 0, 0, jj.data());
    print_array(stdout, "FD", fd.data(), n, 0);
    print_array(stdout, "Cm", cm.data(), n * n, 0);
    print_array(stdout, "J", jj.data(), 6 * n, 0);
    Eigen::VectorXd a = aba(model, data, q, v, tau);
    computeCoriolisMatrix(model, data, q, v);
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Cr = data.C;
    J.setZero();
    computeFrameJacobian(model, data, q, fid, LOCAL_WORLD_ALIGNED, J);
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Jr = J;
    print_array(stdout, "aba", a.data(), n, 0);
    print_array(stdout, "C", Cr.data(), n * n, 0);
    print_array(stdout, "frame_jacobian", Jr.data(), 6 * n, 1);
    std::printf("}\n");
    return 0;
}
