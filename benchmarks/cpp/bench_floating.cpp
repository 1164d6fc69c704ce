// One program for benchmarks/bench_floating.py: the printed C of a free-flyer robot (glue.c,
// its own translation unit) and Pinocchio C++ side by side, interleaved in every pass.
//
//   bench_floating MODEL.txt STATES.bin REPEATS FOOT...
//
// MODEL.txt: written by bench_floating.py, read by floating_model.hpp.  STATES.bin:
// int32 N, nq, nv, then N·nq q (unit quaternions), N·nv v, N·nv tau (float64).  Timed per
// state (best of REPEATS passes over all states):
//   rs_fd(q, v, tau, FD)       vs  aba(model, data, q, v, tau)
//   rs_j(q, J0..J3)            vs  computeJointJacobians + updateFramePlacements +
//                                  getFrameJacobian(LOCAL_WORLD_ALIGNED) of every foot
//   rs_ag(q, Ag)               vs  computeCentroidalMap(model, data, q)
// Prints JSON with the ns figures and, at state 0, both sides' results for the cross-check.
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>

#include "floating_model.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

extern "C" {
void rs_fd(const double *q, const double *qd, const double *qdd, double *FD);
void rs_j(const double *q, const double *qd, const double *qdd, double *J0, double *J1,
          double *J2, double *J3);
void rs_ag(const double *q, const double *qd, const double *qdd, double *Ag);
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
    if (argc < 5) { std::fprintf(stderr, "usage: %s ROBOT.urdf STATES.bin REPEATS FOOT...\n", argv[0]); return 2; }
    Model model = build_floating_model(argv[1]);
    Data data(model);
    std::ifstream in(argv[2], std::ios::binary);
    int hdr[3];
    in.read((char *)hdr, sizeof hdr);
    const int N = hdr[0], nq = hdr[1], nv = hdr[2];
    if (nq != model.nq || nv != model.nv) { std::fprintf(stderr, "nq/nv mismatch\n"); return 2; }
    std::vector<double> Q((size_t)N * nq), V((size_t)N * nv), T((size_t)N * nv);
    in.read((char *)Q.data(), Q.size() * 8);
    in.read((char *)V.data(), V.size() * 8);
    in.read((char *)T.data(), T.size() * 8);
    const int repeats = std::atoi(argv[3]);
    const int nf = argc - 4;
    if (nf > 4) { std::fprintf(stderr, "at most 4 feet\n"); return 2; }
    std::vector<FrameIndex> fid;
    for (int f = 0; f < nf; ++f) fid.push_back(model.getFrameId(argv[4 + f]));
    typedef Eigen::Map<const Eigen::VectorXd> CMap;
    std::vector<double> out((size_t)6 * nv * 4 + nv);
    double *Jo[4] = {out.data(), out.data() + 6 * nv, out.data() + 12 * nv, out.data() + 18 * nv};
    Data::Matrix6x J(6, nv);
    double sink = 0.0;
    double best[6] = {1e300, 1e300, 1e300, 1e300, 1e300, 1e300};
    for (int r = 0; r < repeats; ++r) {
        double t[7];
        t[0] = now_ns();
        for (int k = 0; k < N; ++k) {
            rs_fd(&Q[(size_t)k * nq], &V[(size_t)k * nv], &T[(size_t)k * nv], out.data());
            sink += out[nv - 1];
        }
        t[1] = now_ns();
        for (int k = 0; k < N; ++k) {
            CMap q(&Q[(size_t)k * nq], nq), v(&V[(size_t)k * nv], nv), tau(&T[(size_t)k * nv], nv);
            aba(model, data, q, v, tau);
            sink += data.ddq[nv - 1];
        }
        t[2] = now_ns();
        for (int k = 0; k < N; ++k) {
            rs_j(&Q[(size_t)k * nq], 0, 0, Jo[0], Jo[1], Jo[2], Jo[3]);
            sink += out[6 * nv - 1];
        }
        t[3] = now_ns();
        for (int k = 0; k < N; ++k) {
            CMap q(&Q[(size_t)k * nq], nq);
            computeJointJacobians(model, data, q);
            updateFramePlacements(model, data);
            for (int f = 0; f < nf; ++f) {
                J.setZero();
                getFrameJacobian(model, data, fid[f], LOCAL_WORLD_ALIGNED, J);
                sink += J(0, nv - 1);
            }
        }
        t[4] = now_ns();
        for (int k = 0; k < N; ++k) {
            rs_ag(&Q[(size_t)k * nq], 0, 0, out.data());
            sink += out[6 * nv - 1];
        }
        t[5] = now_ns();
        for (int k = 0; k < N; ++k) {
            CMap q(&Q[(size_t)k * nq], nq);
            computeCentroidalMap(model, data, q);
            sink += data.Ag(5, nv - 1);
        }
        t[6] = now_ns();
        for (int j = 0; j < 6; ++j)
            if ((t[j + 1] - t[j]) / N < best[j]) best[j] = (t[j + 1] - t[j]) / N;
    }
    std::printf("{\"ns_rs_fd\": %.3f, \"ns_aba\": %.3f, \"ns_rs_j\": %.3f, \"ns_frame_jacobians\": %.3f, "
                "\"ns_rs_ag\": %.3f, \"ns_centroidal_map\": %.3f, \"states\": %d, \"repeats\": %d, "
                "\"sink\": %.6g,\n", best[0], best[1], best[2], best[3], best[4], best[5], N,
                repeats, sink);
    CMap q(&Q[0], nq), v(&V[0], nv), tau(&T[0], nv);
    std::vector<double> fd(nv), ag((size_t)6 * nv);
    rs_fd(&Q[0], &V[0], &T[0], fd.data());
    rs_j(&Q[0], 0, 0, Jo[0], Jo[1], Jo[2], Jo[3]);
    rs_ag(&Q[0], 0, 0, ag.data());
    print_array("FD", fd.data(), nv, 0);
    print_array("J", out.data(), (size_t)6 * nv * nf, 0);
    print_array("Ag", ag.data(), (size_t)6 * nv, 0);
    Eigen::VectorXd a = aba(model, data, q, v, tau);
    computeJointJacobians(model, data, q);
    updateFramePlacements(model, data);
    std::vector<double> jr;
    for (int f = 0; f < nf; ++f) {
        J.setZero();
        getFrameJacobian(model, data, fid[f], LOCAL_WORLD_ALIGNED, J);
        RowMat Jr = J;
        jr.insert(jr.end(), Jr.data(), Jr.data() + 6 * nv);
    }
    computeCentroidalMap(model, data, q);
    RowMat Ar = data.Ag;
    print_array("aba", a.data(), nv, 0);
    print_array("frame_jacobians", jr.data(), jr.size(), 0);
    print_array("centroidal_map", Ar.data(), (size_t)6 * nv, 1);
    std::printf("}\n");
    return 0;
}
