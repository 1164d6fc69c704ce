// C++ side of benchmarks/bench_identification.py --cpp: the printed C base regressor Yb
// against Pinocchio's computeJointTorqueRegressor, in one program, on the same states.
//
//   bench_regressor MODEL.txt STATES.bin REPEATS B
//
// MODEL.txt and STATES.bin as for bench_pinocchio.cpp (whose model builder is reused here);
// the printed Yb (n x B) is linked in as rs_yb(q, qd, qdd, Yb) (glue.c).  Prints JSON: ns
// per state (best of REPEATS passes) of each, and both results at state 0 (Pinocchio's
// regressor n x 10n row-major) for the cross-check.
#define main bench_pinocchio_main
#include "bench_pinocchio.cpp"
#undef main
#include <pinocchio/algorithm/regressor.hpp>

extern "C" void rs_yb(const double *q, const double *qd, const double *qdd, double *Yb);

int main(int argc, char **argv)
{
    if (argc < 5) { std::fprintf(stderr, "usage: %s MODEL.txt STATES.bin REPEATS B\n", argv[0]); return 2; }
    Model model = build(argv[1]);
    Data data(model);
    bench_states s;
    if (read_states(argv[2], &s) != 0) { std::fprintf(stderr, "cannot read %s\n", argv[2]); return 2; }
    const int repeats = std::atoi(argv[3]);
    const int b = std::atoi(argv[4]);
    const int n = s.n;
    if (model.nq != n || model.nv != n) { std::fprintf(stderr, "nq %d != n %d\n", (int)model.nq, n); return 2; }
    typedef Eigen::Map<const Eigen::VectorXd> CMap;
    std::vector<double> yb((size_t)n * b);
    double sink = 0.0, best_pin = 1e300, best_yb = 1e300;
    for (int r = 0; r < repeats; ++r) {
        double t0 = now_ns();
        for (int k = 0; k < s.N; ++k) {
            CMap q(s.q + (size_t)k * n, n), v(s.qd + (size_t)k * n, n), a(s.qdd + (size_t)k * n, n);
            computeJointTorqueRegressor(model, data, q, v, a);
            sink += data.jointTorqueRegressor(n - 1, 10 * n - 1);
        }
        double t1 = now_ns();
        for (int k = 0; k < s.N; ++k) {
            rs_yb(s.q + (size_t)k * n, s.qd + (size_t)k * n, s.qdd + (size_t)k * n, yb.data());
            sink += yb[(size_t)n * b - 1];
        }
        double t2 = now_ns();
        if ((t1 - t0) / s.N < best_pin) best_pin = (t1 - t0) / s.N;
        if ((t2 - t1) / s.N < best_yb) best_yb = (t2 - t1) / s.N;
    }
    CMap q(s.q, n), v(s.qd, n), a(s.qdd, n);
    computeJointTorqueRegressor(model, data, q, v, a);
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Yr = data.jointTorqueRegressor;
    rs_yb(s.q, s.qd, s.qdd, yb.data());
    std::printf("{\"ns_pinocchio_regressor\": %.3f, \"ns_yb\": %.3f, \"states\": %d, \"repeats\": %d, \"sink\": %.6g,\n",
                best_pin, best_yb, s.N, repeats, sink);
    print_array(stdout, "Y_pinocchio", Yr.data(), n * 10 * n, 0);
    print_array(stdout, "Yb", yb.data(), n * b, 1);
    std::printf("}\n");
    return 0;
}
