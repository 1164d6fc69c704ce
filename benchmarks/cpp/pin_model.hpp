// The Pinocchio model of a benchmark's MODEL.txt (written by benchmarks/bench_eval_speed.py
// model_text from robosym's Mechanism, the same numbers tests/pinref.py uses): line 1
// "n gx gy gz"; then one line per joint:
//   parent kind ax ay az R00..R22 tx ty tz mass cx cy cz I00..I22
// kind: 0 revolute, 1 prismatic.  An axis equal to +x/+y/+z uses Pinocchio's aligned joint
// (JointModelRX/RY/RZ, PX/PY/PZ; its fast path), any other the *Unaligned joint.  Shared by
// bench_pinocchio.cpp and bench_fd.cpp.
#ifndef ROBOSYM_BENCH_PIN_MODEL_HPP
#define ROBOSYM_BENCH_PIN_MODEL_HPP
#include <pinocchio/multibody.hpp>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

static pinocchio::Model build(const char *path)
{
    std::ifstream in(path);
    int n;
    double g[3];
    in >> n >> g[0] >> g[1] >> g[2];
    using namespace pinocchio;
    Model model;
    model.gravity = Motion(Eigen::Vector3d(g[0], g[1], g[2]), Eigen::Vector3d::Zero());
    for (int i = 0; i < n; ++i) {
        int parent, kind;
        Eigen::Vector3d axis, t, com;
        Eigen::Matrix3d R, I;
        double mass;
        in >> parent >> kind >> axis[0] >> axis[1] >> axis[2];
        for (int u = 0; u < 3; ++u) for (int v = 0; v < 3; ++v) in >> R(u, v);
        in >> t[0] >> t[1] >> t[2] >> mass >> com[0] >> com[1] >> com[2];
        for (int u = 0; u < 3; ++u) for (int v = 0; v < 3; ++v) in >> I(u, v);
        if (!in) { std::fprintf(stderr, "%s: cannot parse joint %d\n", path, i + 1); std::exit(2); }
        SE3 placement(R, t);
        JointIndex p = (JointIndex)(parent + 1);
        std::string name = "j" + std::to_string(i + 1);
        int aligned = -1;
        for (int k = 0; k < 3; ++k)
            if (axis[k] == 1.0 && axis[(k + 1) % 3] == 0.0 && axis[(k + 2) % 3] == 0.0) aligned = k;
        JointIndex id;
        if (kind == 0) {
            if (aligned == 0) id = model.addJoint(p, JointModelRX(), placement, name);
            else if (aligned == 1) id = model.addJoint(p, JointModelRY(), placement, name);
            else if (aligned == 2) id = model.addJoint(p, JointModelRZ(), placement, name);
            else id = model.addJoint(p, JointModelRevoluteUnaligned(axis), placement, name);
        } else {
            if (aligned == 0) id = model.addJoint(p, JointModelPX(), placement, name);
            else if (aligned == 1) id = model.addJoint(p, JointModelPY(), placement, name);
            else if (aligned == 2) id = model.addJoint(p, JointModelPZ(), placement, name);
            else id = model.addJoint(p, JointModelPrismaticUnaligned(axis), placement, name);
        }
        model.appendBodyToJoint(id, Inertia(mass, com, Symmetric3(I)), SE3::Identity());
    }
    return model;
}

#endif
