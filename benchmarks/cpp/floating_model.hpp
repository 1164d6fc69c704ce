// Pinocchio's free-flyer model from the numbers benchmarks/bench_floating.py writes
// (bench_floating.model_text, from pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer());
// the wheel ships no urdfdom headers for the C++ parser): "njoints nframes gx gy gz", then
// per joint after the universe "parent kind ax ay az R00..R22 tx ty tz mass cx cy cz
// I00..I22" (kind 0 free-flyer, 1 revolute, 2 prismatic; aligned axes use JointModelRX..
// / PX..), then per frame "name parent_joint R00..R22 tx ty tz".  Used by bench_floating.cpp
// and bench_floating_derivatives.cpp.
#pragma once

#include <pinocchio/multibody.hpp>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

static pinocchio::Model build_floating_model(const char *path)
{
    std::ifstream in(path);
    int nj, nf;
    double g[3];
    in >> nj >> nf >> g[0] >> g[1] >> g[2];
    using namespace pinocchio;
    Model model;
    model.gravity = Motion(Eigen::Vector3d(g[0], g[1], g[2]), Eigen::Vector3d::Zero());
    for (int i = 1; i < nj; ++i) {
        int parent, kind;
        Eigen::Vector3d axis, t, com;
        Eigen::Matrix3d R, I;
        double mass;
        in >> parent >> kind >> axis[0] >> axis[1] >> axis[2];
        for (int u = 0; u < 3; ++u) for (int v = 0; v < 3; ++v) in >> R(u, v);
        in >> t[0] >> t[1] >> t[2] >> mass >> com[0] >> com[1] >> com[2];
        for (int u = 0; u < 3; ++u) for (int v = 0; v < 3; ++v) in >> I(u, v);
        SE3 placement(R, t);
        std::string name = "j" + std::to_string(i);
        JointIndex id;
        int aligned = -1;
        for (int k = 0; k < 3; ++k)
            if (axis[k] == 1.0 && axis[(k + 1) % 3] == 0.0 && axis[(k + 2) % 3] == 0.0) aligned = k;
        if (kind == 0) id = model.addJoint(parent, JointModelFreeFlyer(), placement, name);
        else if (kind == 1 && aligned == 0) id = model.addJoint(parent, JointModelRX(), placement, name);
        else if (kind == 1 && aligned == 1) id = model.addJoint(parent, JointModelRY(), placement, name);
        else if (kind == 1 && aligned == 2) id = model.addJoint(parent, JointModelRZ(), placement, name);
        else if (kind == 1) id = model.addJoint(parent, JointModelRevoluteUnaligned(axis), placement, name);
        else if (aligned == 0) id = model.addJoint(parent, JointModelPX(), placement, name);
        else if (aligned == 1) id = model.addJoint(parent, JointModelPY(), placement, name);
        else if (aligned == 2) id = model.addJoint(parent, JointModelPZ(), placement, name);
        else id = model.addJoint(parent, JointModelPrismaticUnaligned(axis), placement, name);
        model.appendBodyToJoint(id, Inertia(mass, com, I), SE3::Identity());
    }
    for (int f = 0; f < nf; ++f) {
        std::string name;
        int parent;
        Eigen::Matrix3d R;
        Eigen::Vector3d t;
        in >> name >> parent;
        for (int u = 0; u < 3; ++u) for (int v = 0; v < 3; ++v) in >> R(u, v);
        in >> t[0] >> t[1] >> t[2];
        model.addFrame(Frame(name, (JointIndex)parent, (FrameIndex)0, SE3(R, t), OP_FRAME));
    }
    if (!in) { std::fprintf(stderr, "%s: cannot parse\n", path); std::exit(2); }
    return model;
}

