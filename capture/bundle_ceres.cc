// capture/bundle_ceres.cc: the Ceres bundle adjustment behind kt_extrinsics_solve
// (extrinsics.h, step 5). Parameter blocks: per camera camera_from_world as a
// quaternion (x y z w, EigenQuaternionManifold, our storage order) and a translation,
// and the intrinsics [fx fy cx cy k1 k2 p1 p2 k3 k4 k5 k6] (camera.h's order); per
// capture time world_from_board as a quaternion and a translation. Camera 0's pose is
// constant (the gauge). Residuals are pixels through OpenCV's distortion model
// (camera.h), differentiated by Ceres' automatic differentiation: the model is written
// once more here as a template, and the reprojection RMS extrinsics.c computes through
// kt_camera_project_camera after the solve checks the two agree.

#include <ceres/ceres.h>
#include <glog/logging.h>

#include <array>
#include <cstdio>
#include <cstring>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "capture/extrinsics.h"

namespace {

constexpr int kIntrinsics = 12;

template <typename T>
void rotate(const T *q, const T *p, T *out)
{
    // p + w t + v x t with t = 2 v x p (q = x y z w, unit: the manifold keeps it so).
    const T t[3] = {T(2) * (q[1] * p[2] - q[2] * p[1]), T(2) * (q[2] * p[0] - q[0] * p[2]),
                    T(2) * (q[0] * p[1] - q[1] * p[0])};
    out[0] = p[0] + q[3] * t[0] + (q[1] * t[2] - q[2] * t[1]);
    out[1] = p[1] + q[3] * t[1] + (q[2] * t[0] - q[0] * t[2]);
    out[2] = p[2] + q[3] * t[2] + (q[0] * t[1] - q[1] * t[0]);
}

struct Reprojection {
    Reprojection(const kt_vec3 &point, const double px[2]) : X{point.x, point.y, point.z}, u{px[0], px[1]} {}

    template <typename T>
    bool operator()(const T *cq, const T *ct, const T *bq, const T *bt, const T *k, T *r) const
    {
        const T pb[3] = {T(X[0]), T(X[1]), T(X[2])};
        T pw[3], pc[3];
        rotate(bq, pb, pw);
        for (int i = 0; i < 3; ++i)
            pw[i] += bt[i];
        rotate(cq, pw, pc);
        for (int i = 0; i < 3; ++i)
            pc[i] += ct[i];
        if (!(pc[2] > T(0)))
            return false; // behind the camera: Ceres rejects the step
        const T x = pc[0] / pc[2], y = pc[1] / pc[2];
        const T r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
        const T den = T(1) + k[9] * r2 + k[10] * r4 + k[11] * r6;
        if (!(den > T(0)))
            return false; // the rational model's pole
        const T radial = (T(1) + k[4] * r2 + k[5] * r4 + k[8] * r6) / den;
        const T xd = x * radial + T(2) * k[6] * x * y + k[7] * (r2 + T(2) * x * x);
        const T yd = y * radial + k[6] * (r2 + T(2) * y * y) + T(2) * k[7] * x * y;
        r[0] = k[0] * xd + k[2] - T(u[0]);
        r[1] = k[1] * yd + k[3] - T(u[1]);
        return true;
    }

    double X[3], u[2];
};

struct Pose {
    double q[4], t[3];
};

Pose load(const kt_xform &x)
{
    return Pose{{x.q.x, x.q.y, x.q.z, x.q.w}, {x.t.x, x.t.y, x.t.z}};
}

kt_xform store(const Pose &p)
{
    kt_quat q = kt_quat_normalize(kt_quat_make(p.q[0], p.q[1], p.q[2], p.q[3]));
    return kt_xform_make(kt_vec3_make(p.t[0], p.t[1], p.t[2]), q);
}

kt_status adjust(kt__bundle_problem *p, kt__bundle_summary *summary)
{
    FLAGS_minloglevel = google::GLOG_FATAL; // the summary carries what we report
    std::vector<Pose> cams(p->camera_count), boards(p->time_count);
    std::vector<std::array<double, kIntrinsics>> intr(p->camera_count);
    for (size_t c = 0; c < p->camera_count; ++c) {
        cams[c] = load(p->camera_from_world[c]);
        const kt_camera &k = p->cameras[c];
        intr[c] = {k.fx, k.fy, k.cx, k.cy, 0, 0, 0, 0, 0, 0, 0, 0};
        for (int i = 0; i < KT_CAMERA_DISTORTION_MAX; ++i)
            intr[c][(size_t)(4 + i)] = k.distortion[i];
    }
    for (size_t t = 0; t < p->time_count; ++t)
        boards[t] = load(p->world_from_board[t]);

    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::EigenQuaternionManifold quat;
    ceres::HuberLoss loss(p->loss_scale);
    std::vector<std::unique_ptr<ceres::Manifold>> subsets;
    ceres::Problem problem(po);
    for (size_t i = 0; i < p->obs_count; ++i) {
        const kt__bundle_obs &o = p->obs[i];
        auto *cost = new ceres::AutoDiffCostFunction<Reprojection, 2, 4, 3, 4, 3, kIntrinsics>(
            new Reprojection(p->board_points[o.point], o.px));
        problem.AddResidualBlock(cost, &loss, cams[o.camera].q, cams[o.camera].t, boards[o.time].q, boards[o.time].t,
                                 intr[o.camera].data());
    }
    for (size_t c = 0; c < p->camera_count; ++c) {
        if (!problem.HasParameterBlock(cams[c].q))
            continue;
        problem.SetManifold(cams[c].q, &quat);
        if (c == 0) {
            problem.SetParameterBlockConstant(cams[c].q);
            problem.SetParameterBlockConstant(cams[c].t);
        }
        const size_t used = 4 + p->cameras[c].distortion_count;
        if (!p->refine_intrinsics) {
            problem.SetParameterBlockConstant(intr[c].data());
        } else if (used < (size_t)kIntrinsics) {
            std::vector<int> fixed;
            for (int i = (int)used; i < kIntrinsics; ++i)
                fixed.push_back(i);
            subsets.emplace_back(new ceres::SubsetManifold(kIntrinsics, fixed));
            problem.SetManifold(intr[c].data(), subsets.back().get());
        }
    }
    for (size_t t = 0; t < p->time_count; ++t)
        if (problem.HasParameterBlock(boards[t].q))
            problem.SetManifold(boards[t].q, &quat);

    ceres::Solver::Options so;
    so.max_num_iterations = p->max_iterations;
    so.num_threads = p->threads;
    so.logging_type = ceres::SILENT;
    so.minimizer_progress_to_stdout = false;
    so.function_tolerance = 1e-12;
    so.gradient_tolerance = 1e-12;
    so.parameter_tolerance = 1e-12;
    // The board poses only touch the cameras (the classic bundle structure): a Schur
    // complement on them leaves a small dense camera system.
    if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) {
        so.linear_solver_type = ceres::SPARSE_SCHUR;
        so.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
    } else {
        so.linear_solver_type = ceres::DENSE_SCHUR;
    }
    std::string err;
    if (!so.IsValid(&err))
        return kt_fail(KT_ERR_DEPENDENCY, "extrinsics: Ceres rejected the options: %s", err.c_str());
    ceres::Solver::Summary cs;
    ceres::Solve(so, &problem, &cs);

    kt__bundle_summary s;
    std::memset(&s, 0, sizeof s);
    s.iterations = cs.iterations.empty() ? 0 : (int)cs.iterations.size() - 1; // entry 0 is the start
    s.converged = cs.termination_type == ceres::CONVERGENCE;
    s.usable = cs.IsSolutionUsable();
    s.solve_time = cs.total_time_in_seconds;
    std::snprintf(s.message, sizeof s.message, "%s", cs.message.c_str());
    if (s.usable) {
        for (size_t c = 0; c < p->camera_count; ++c) {
            p->camera_from_world[c] = store(cams[c]);
            kt_camera &k = p->cameras[c];
            k.fx = intr[c][0], k.fy = intr[c][1], k.cx = intr[c][2], k.cy = intr[c][3];
            for (size_t i = 0; i < k.distortion_count; ++i)
                k.distortion[i] = intr[c][4 + i];
        }
        for (size_t t = 0; t < p->time_count; ++t)
            p->world_from_board[t] = store(boards[t]);
    }
    *summary = s;
    return KT_OK;
}

} // namespace

extern "C" kt_status kt__bundle_adjust(kt__bundle_problem *p, kt__bundle_summary *summary)
{
    try {
        return adjust(p, summary);
    } catch (const std::bad_alloc &) {
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "extrinsics: out of memory in the bundle adjustment");
    } catch (const std::exception &e) {
        return kt_fail(KT_ERR_DEPENDENCY, "extrinsics: bundle adjustment: %s", e.what());
    } catch (...) {
        return kt_fail(KT_ERR_DEPENDENCY, "extrinsics: bundle adjustment: unknown exception");
    }
}
