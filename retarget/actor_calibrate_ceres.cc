// retarget/actor_calibrate_ceres.cc: the actor calibration problem in Ceres
// (actor_calibrate.h): per-frame poses on a manifold of our own (skeleton.h's tangent),
// shared segment scales, tag poses and marker offsets, robust data terms, weak priors,
// the pose blocks eliminated by the Schur complement. Every exception is caught.

#include "retarget/actor_calibrate_internal.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <new>
#include <vector>

namespace {

// Unit quaternion helpers on any scalar (double or ceres::Jet), x y z w order.
template <typename T>
void qmul(const T a[4], const T b[4], T out[4])
{
    const T x = a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1];
    const T y = a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0];
    const T z = a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3];
    const T w = a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2];
    out[0] = x, out[1] = y, out[2] = z, out[3] = w;
}

template <typename T>
void qrot(const T q[4], const T v[3], T out[3])
{
    // v + 2 w (u x v) + 2 u x (u x v), u the vector part.
    const T c1[3] = {q[1] * v[2] - q[2] * v[1], q[2] * v[0] - q[0] * v[2], q[0] * v[1] - q[1] * v[0]};
    const T c2[3] = {q[1] * c1[2] - q[2] * c1[1], q[2] * c1[0] - q[0] * c1[2], q[0] * c1[1] - q[1] * c1[0]};
    for (int k = 0; k < 3; ++k)
        out[k] = v[k] + T(2.0) * (q[3] * c1[k] + c2[k]);
}

// Rotation vector of a unit quaternion (shortest arc), safe for Jets at identity.
template <typename T>
void qlog2(const T qin[4], T out[3])
{
    T q[4] = {qin[0], qin[1], qin[2], qin[3]};
    if (q[3] < T(0.0))
        for (T &c : q)
            c = -c;
    const T n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2];
    T k;
    if (n2 < T(1e-20)) {
        k = T(2.0) / q[3];
    } else {
        const T n = sqrt(n2);
        k = T(2.0) * atan2(n, q[3]) / n;
    }
    out[0] = k * q[0], out[1] = k * q[1], out[2] = k * q[2];
}

// The pose vector (skeleton.h) as a manifold with skeleton.h's own tangent: ball and
// free rotations by left increments q <- exp(d/2) q, everything else additively.
class PoseManifold final : public ceres::Manifold {
  public:
    explicit PoseManifold(const kt_skeleton *s) : s_(s) {}
    int AmbientSize() const override { return (int)s_->param_count; }
    int TangentSize() const override { return (int)s_->dof_count; }
    bool Plus(const double *x, const double *delta, double *out) const override
    {
        kt_pose_retract(s_, x, delta, 1.0, out);
        return true;
    }
    bool Minus(const double *y, const double *x, double *out) const override
    {
        kt_pose_difference(s_, y, x, out);
        return true;
    }
    // d/dd exp(d/2) q at 0 = 0.5 * d/da ([a, 0] q): rows x y z: w I - [v]x, row w: -v^T.
    bool PlusJacobian(const double *x, double *J) const override { return fill(x, J, false); }
    // A left inverse: the quaternion columns above are orthonormal times 0.5, so 2 P^T.
    bool MinusJacobian(const double *x, double *J) const override { return fill(x, J, true); }

  private:
    bool fill(const double *x, double *J, bool minus) const
    {
        const size_t np = s_->param_count, nd = s_->dof_count;
        std::fill(J, J + np * nd, 0.0);
        // Plus: J[param * nd + dof]; Minus: J[dof * np + param].
        auto at = [&](size_t param, size_t dof) -> double & { return minus ? J[dof * np + param] : J[param * nd + dof]; };
        for (size_t j = 0; j < s_->joint_count; ++j) {
            const kt_joint &jt = s_->joints[j];
            size_t po = jt.param_offset, d0 = jt.dof_offset;
            if (jt.type == KT_JOINT_FREE) {
                for (int k = 0; k < 3; ++k)
                    at(po + (size_t)k, d0 + (size_t)k) = 1.0;
                po += 3, d0 += 3;
            }
            if (jt.type == KT_JOINT_FREE || jt.type == KT_JOINT_BALL) {
                const double *q = x + po;
                const double P[12] = {q[3], q[2], -q[1], -q[2], q[3], q[0], q[1], -q[0], q[3], -q[0], -q[1], -q[2]};
                const double f = minus ? 2.0 : 0.5;
                for (int r = 0; r < 4; ++r)
                    for (int c = 0; c < 3; ++c)
                        at(po + (size_t)r, d0 + (size_t)c) = f * P[r * 3 + c];
            } else if (jt.type == KT_JOINT_HINGE || jt.type == KT_JOINT_PRISMATIC) {
                at(po, d0) = 1.0;
            }
        }
        return true;
    }
    const kt_skeleton *s_;
};

// One sample: the bound point (and frame, for tags) by forward kinematics along the
// joint's chain with scaled rest offsets, minus the sample, times the sqrt weights.
struct ObsCost {
    const kt__calib_problem *p;
    const kt__calib_obs *o;
    std::vector<size_t> chain; // root first
    bool tag;

    template <typename T>
    bool operator()(T const *const *par, T *res) const
    {
        const kt_skeleton *s = p->skel;
        const T *pose = par[0], *sc = par[1], *it = par[2];
        T R[4] = {T(0.0), T(0.0), T(0.0), T(1.0)}, t[3] = {T(0.0), T(0.0), T(0.0)};
        for (size_t j : chain) {
            const kt_joint &jt = s->joints[j];
            const int g = jt.parent >= 0 ? p->scale_group[jt.parent] : -1;
            const T f = g >= 0 ? sc[g] : T(1.0);
            T lt[3] = {T(jt.rest.t.x) * f, T(jt.rest.t.y) * f, T(jt.rest.t.z) * f};
            T lq[4] = {T(jt.rest.q.x), T(jt.rest.q.y), T(jt.rest.q.z), T(jt.rest.q.w)};
            const T *m = pose + jt.param_offset;
            T mq[4] = {T(0.0), T(0.0), T(0.0), T(1.0)};
            if (jt.type == KT_JOINT_FREE) {
                for (int k = 0; k < 3; ++k)
                    lt[k] += m[k];
                for (int k = 0; k < 4; ++k)
                    mq[k] = m[3 + k];
            } else if (jt.type == KT_JOINT_BALL) {
                for (int k = 0; k < 4; ++k)
                    mq[k] = m[k];
            } else if (jt.type == KT_JOINT_HINGE) {
                const T h = m[0] * T(0.5);
                const T sh = sin(h);
                mq[0] = T(jt.axis.x) * sh, mq[1] = T(jt.axis.y) * sh, mq[2] = T(jt.axis.z) * sh, mq[3] = cos(h);
            } else if (jt.type == KT_JOINT_PRISMATIC) {
                const T a[3] = {T(jt.axis.x) * m[0], T(jt.axis.y) * m[0], T(jt.axis.z) * m[0]};
                T ra[3];
                qrot(lq, a, ra);
                for (int k = 0; k < 3; ++k)
                    lt[k] += ra[k];
            }
            T q2[4], wt[3];
            qmul(lq, mq, q2);
            qrot(R, lt, wt);
            for (int k = 0; k < 3; ++k)
                t[k] += wt[k];
            T R2[4];
            qmul(R, q2, R2);
            for (int k = 0; k < 4; ++k)
                R[k] = R2[k];
        }
        T pt[3];
        qrot(R, it, pt);
        for (int k = 0; k < 3; ++k)
            res[k] = (t[k] + pt[k] - T(o->p[k])) * T(o->sw_position);
        if (tag && o->has_orientation) {
            const T *iq = par[3];
            T qa[4], e[4], v[3];
            qmul(R, iq, qa);
            const T inv[4] = {T(-o->q[0]), T(-o->q[1]), T(-o->q[2]), T(o->q[3])};
            qmul(qa, inv, e);
            qlog2(e, v);
            for (int k = 0; k < 3; ++k)
                res[3 + k] = v[k] * T(o->sw_orientation);
        }
        return true;
    }
};

struct RotationPrior {
    double q0inv[4];
    double sw;
    template <typename T>
    bool operator()(const T *q, T *res) const
    {
        const T inv[4] = {T(q0inv[0]), T(q0inv[1]), T(q0inv[2]), T(q0inv[3])};
        T e[4], v[3];
        qmul(q, inv, e);
        qlog2(e, v);
        for (int k = 0; k < 3; ++k)
            res[k] = v[k] * T(sw);
        return true;
    }
};

struct VectorPrior {
    std::vector<double> centre;
    double sw;
    template <typename T>
    bool operator()(T const *const *par, T *res) const
    {
        for (size_t k = 0; k < centre.size(); ++k)
            res[k] = (par[0][k] - T(centre[k])) * T(sw);
        return true;
    }
};

// The per-frame solve's own pose terms (actor_solve.h, solver/ik.h), so that the window
// poses minimise the objective the per-frame solve minimises on the calibrated actor:
//   natural pose: sw_natural * tangent(pose) for every DoF (the rest pose is zero in
//                 tangent coordinates, skeleton.h), ik.h's h = sum w (theta - theta')^2;
//   joint limits: sw_limit * (sqrt(e^2 + eps^2) - eps), e = v - clamp(v, lo, hi), for every
//                 limited DoF v: an exterior penalty (Nocedal and Wright 2006, "Numerical
//                 Optimization", sec. 17.1) standing in for kt_ik's active-set bounds, as
//                 Ceres' bounds act on ambient parameters and cannot bound a ball's rotation
//                 vector. The residual is the pseudo-Huber function of e (Hartley and
//                 Zisserman 2004, "Multiple View Geometry", A6.8): quadratic within eps of
//                 the limit, so its Jacobian is continuous there (zero at the limit; with a
//                 linear residual, a kink, the trust region kept mispredicting the DoFs that
//                 cross a limit), and linear beyond, so the cost grows with e^2 like every
//                 other term. A squared residual (e |e|, tried before) has a quartic cost:
//                 its Gauss-Newton model is flat at the limit, so steps crossed limits by
//                 0.1 rad, the cost rose a thousandfold and was rejected, over and over,
//                 and the solve ran into its iteration cap on every test case.
// Without the limits the window settles on poses the per-frame solve may not take
// (the three spine joints, which carry no marker, trading +-40 deg against each other;
// a hyper-extended knee), and the markerset absorbs them: the calibrated actor then
// fits no better than the template under the limits.
struct PoseTerms {
    const kt_skeleton *s;
    double sw_natural, sw_limit, eps;
    int residuals() const
    {
        int n = sw_natural > 0.0 ? (int)s->dof_count : 0;
        if (sw_limit > 0.0)
            for (size_t j = 0; j < s->joint_count; ++j) {
                const kt_joint &jt = s->joints[j];
                if (jt.has_limits)
                    n += jt.type == KT_JOINT_FREE ? 3 : (int)jt.dof_count;
            }
        return n;
    }
    template <typename T>
    static T beyond(const T &v, double lo, double hi)
    {
        if (v > T(hi))
            return v - T(hi);
        if (v < T(lo))
            return v - T(lo);
        return T(0.0);
    }
    template <typename T>
    bool operator()(T const *const *par, T *res) const
    {
        const T *x = par[0];
        int r = 0, rl = sw_natural > 0.0 ? (int)s->dof_count : 0;
        for (size_t j = 0; j < s->joint_count; ++j) {
            const kt_joint &jt = s->joints[j];
            const T *m = x + jt.param_offset;
            T tan[6];
            int nt = 0, rot0 = 0;
            if (jt.type == KT_JOINT_FREE) {
                for (int k = 0; k < 3; ++k)
                    tan[k] = m[k];
                qlog2(m + 3, tan + 3);
                nt = 6, rot0 = 3;
            } else if (jt.type == KT_JOINT_BALL) {
                qlog2(m, tan);
                nt = 3;
            } else if (jt.type == KT_JOINT_HINGE || jt.type == KT_JOINT_PRISMATIC) {
                tan[0] = m[0];
                nt = 1;
            }
            if (sw_natural > 0.0)
                for (int k = 0; k < nt; ++k)
                    res[r++] = tan[k] * T(sw_natural);
            if (sw_limit > 0.0 && jt.has_limits)
                for (int k = rot0; k < nt; ++k)
                {
                    const T e = beyond(tan[k], jt.lower[k - rot0], jt.upper[k - rot0]);
                    /* Exactly zero inside (sqrt's derivative is finite away from 0 only). */
                    res[rl++] = e == T(0.0) ? T(0.0) : (sqrt(e * e + T(eps * eps)) - T(eps)) * T(sw_limit);
                }
        }
        return true;
    }
};

kt_status run(kt__calib_problem *p)
{
    google::SetStderrLogging(google::GLOG_FATAL);
    const kt_skeleton *s = p->skel;
    const size_t np = s->param_count;
    // Every non-eliminated parameter block (the scales, then each item's offset and
    // rotation, in the items' order) lives in this one array, so their addresses ascend in
    // that order. Ceres orders the blocks of an elimination group by address (a
    // ParameterBlockOrdering group is a std::set<double *>), and that order is the order of
    // the reduced camera-like system its dense Cholesky factors: with the scales in a
    // vector of their own, wherever malloc put it before or after the items (which depends
    // on what the process allocated and freed earlier, e.g. the tracker's threads in
    // `kinetag demo`), the sums ran in another order and the calibrated actor changed in
    // the 11th digit. The pose blocks (group 0) are one array already, frame after frame.
    const size_t ns_store = p->group_count ? p->group_count : 1;
    constexpr size_t kItemStride = 7; // t[3] q[4]
    std::vector<double> store(ns_store + kItemStride * p->item_count, 1.0);
    for (size_t g = 0; g < p->group_count; ++g)
        store[g] = p->scales[g];
    auto item_t = [&](size_t i) { return store.data() + ns_store + kItemStride * i; };
    auto item_q = [&](size_t i) { return store.data() + ns_store + kItemStride * i + 3; };
    for (size_t i = 0; i < p->item_count; ++i) {
        std::copy(p->items[i].t, p->items[i].t + 3, item_t(i));
        std::copy(p->items[i].q, p->items[i].q + 4, item_q(i));
    }

    PoseManifold pose_manifold(s);
    ceres::EigenQuaternionManifold quat_manifold;
    std::unique_ptr<ceres::LossFunction> loss;
    if (p->loss == KT_CERES_LOSS_HUBER)
        loss.reset(new ceres::HuberLoss(p->loss_scale));
    else if (p->loss == KT_CERES_LOSS_CAUCHY)
        loss.reset(new ceres::CauchyLoss(p->loss_scale));

    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    double *scales = store.data();
    const int ns = (int)ns_store;

    std::vector<std::vector<size_t>> chains(s->joint_count);
    for (size_t j = 0; j < s->joint_count; ++j) {
        for (int k = (int)j; k >= 0; k = s->joints[k].parent)
            chains[j].insert(chains[j].begin(), (size_t)k);
    }
    std::vector<char> frame_used(p->frame_count, 0), item_used(p->item_count, 0);
    constexpr int kStride = 8;
    for (size_t i = 0; i < p->obs_count; ++i) {
        const kt__calib_obs &o = p->obs[i];
        kt__calib_item &it = p->items[o.item];
        ObsCost *f = new ObsCost{p, &o, chains[it.joint], it.is_tag != 0};
        auto *cost = new ceres::DynamicAutoDiffCostFunction<ObsCost, kStride>(f);
        cost->AddParameterBlock((int)np);
        cost->AddParameterBlock(ns);
        cost->AddParameterBlock(3);
        std::vector<double *> blocks = {p->poses + o.frame * np, scales, item_t(o.item)};
        if (it.is_tag) {
            cost->AddParameterBlock(4);
            blocks.push_back(item_q(o.item));
        }
        cost->SetNumResiduals(it.is_tag && o.has_orientation ? 6 : 3);
        problem.AddResidualBlock(cost, loss.get(), blocks);
        frame_used[o.frame] = 1;
        item_used[o.item] = 1;
    }
    // A very weak prior (sigma 1000 rad / m per parameter) toward each frame's initial pose: a DoF
    // that no sample touches (the toes, which carry no marker; a limb's twist seen by one
    // marker) otherwise gives a zero column and a singular Schur block, which Ceres'
    // dense Cholesky reports (and LM's scaled diagonal cannot repair: it is zero there).
    for (size_t f = 0; f < p->frame_count; ++f)
        if (frame_used[f]) {
            problem.SetManifold(p->poses + f * np, &pose_manifold);
            double *x = p->poses + f * np;
            auto *pp = new ceres::DynamicAutoDiffCostFunction<VectorPrior, kStride>(
                new VectorPrior{std::vector<double>(x, x + np), p->sw_pose > 0.0 ? p->sw_pose : 1e-3});
            pp->AddParameterBlock((int)np);
            pp->SetNumResiduals((int)np);
            problem.AddResidualBlock(pp, nullptr, x);
            if (p->sw_natural > 0.0 || p->sw_limit > 0.0) {
                PoseTerms terms{s, p->sw_natural, p->sw_limit, p->limit_eps > 0.0 ? p->limit_eps : 1e-2};
                const int nr = terms.residuals();
                if (nr > 0) {
                    auto *pt = new ceres::DynamicAutoDiffCostFunction<PoseTerms, kStride>(new PoseTerms(terms));
                    pt->AddParameterBlock((int)np);
                    pt->SetNumResiduals(nr);
                    problem.AddResidualBlock(pt, nullptr, x);
                }
            }
        }
    if (p->fix_scales || p->group_count == 0) {
        problem.SetParameterBlockConstant(scales);
    } else {
        auto *prior = new ceres::DynamicAutoDiffCostFunction<VectorPrior, kStride>(
            new VectorPrior{std::vector<double>((size_t)ns, 1.0), p->sw_scale});
        prior->AddParameterBlock(ns);
        prior->SetNumResiduals(ns);
        problem.AddResidualBlock(prior, nullptr, scales);
    }
    for (size_t i = 0; i < p->item_count; ++i) {
        kt__calib_item &it = p->items[i];
        if (!item_used[i])
            continue;
        if (it.is_tag)
            problem.SetManifold(item_q(i), &quat_manifold);
        if (it.fixed) {
            problem.SetParameterBlockConstant(item_t(i));
            if (it.is_tag)
                problem.SetParameterBlockConstant(item_q(i));
            continue;
        }
        auto *tp = new ceres::DynamicAutoDiffCostFunction<VectorPrior, kStride>(
            new VectorPrior{std::vector<double>(it.t0, it.t0 + 3), it.sw_offset});
        tp->AddParameterBlock(3);
        tp->SetNumResiduals(3);
        problem.AddResidualBlock(tp, nullptr, item_t(i));
        if (it.is_tag) {
            RotationPrior *rp = new RotationPrior{{-it.q0[0], -it.q0[1], -it.q0[2], it.q0[3]}, it.sw_rotation};
            problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RotationPrior, 3, 4>(rp), nullptr, item_q(i));
        }
    }

    ceres::Solver::Options so;
    so.max_num_iterations = p->max_iterations;
    so.linear_solver_type = ceres::DENSE_SCHUR;
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (size_t f = 0; f < p->frame_count; ++f)
        if (frame_used[f])
            ordering->AddElementToGroup(p->poses + f * np, 0);
    ordering->AddElementToGroup(scales, 1);
    for (size_t i = 0; i < p->item_count; ++i)
        if (item_used[i]) {
            ordering->AddElementToGroup(item_t(i), 1);
            if (p->items[i].is_tag)
                ordering->AddElementToGroup(item_q(i), 1);
        }
    so.linear_solver_ordering = ordering;
    /* Powell's dogleg (Nocedal and Wright 2006, sec. 4.1) rather than Levenberg-Marquardt:
     * the window's gauge-like directions (a leaf bone's rotation against its markers, a
     * spine segment's twist, the neck's length against the head markers) are held only by
     * weak priors; LM's radius grew to 1e5 on the well-modelled steps and then overshot
     * along them, was rejected, shrank, and crept (100 iterations, the cap, on every
     * synthetic case; dogleg: 11 to 70). The tolerances are relative: a cost change of
     * 1e-8 of a cost in sigma units (1 cm) is far below a micrometre; gradient and
     * parameter at Ceres' defaults. */
    so.trust_region_strategy_type = ceres::DOGLEG;
    so.function_tolerance = 1e-8;
    so.gradient_tolerance = 1e-10;
    so.parameter_tolerance = 1e-8;
    so.logging_type = ceres::SILENT;
    so.minimizer_progress_to_stdout = false;
    // One thread: with more, Ceres's Schur eliminator adds the frames' contributions into
    // the shared blocks of the reduced system in whatever order its threads finish, so the
    // floating-point sums, and the calibrated actor, changed from run to run in the last
    // digits (tests/cli/test_determinism.c). Same inputs, same bytes.
    so.num_threads = 1;
    std::string err;
    if (!so.IsValid(&err))
        return kt_fail(KT_ERR_DEPENDENCY, "actor_calibrate: Ceres rejected the options: %s", err.c_str());
    ceres::Solver::Summary sum;
    ceres::Solve(so, &problem, &sum);
    p->iterations = sum.iterations.empty() ? 0 : (int)sum.iterations.size() - 1;
    p->converged = sum.termination_type == ceres::CONVERGENCE;
    p->initial_cost = sum.initial_cost;
    p->final_cost = sum.final_cost;
    p->seconds = sum.total_time_in_seconds;
    std::snprintf(p->message, sizeof p->message, "%s", sum.message.c_str());
    if (!sum.IsSolutionUsable())
        return kt_fail(KT_ERR_DEPENDENCY, "actor_calibrate: Ceres found no usable solution: %s", sum.message.c_str());
    for (size_t g = 0; g < p->group_count; ++g)
        p->scales[g] = store[g];
    for (size_t i = 0; i < p->item_count; ++i) {
        std::copy(item_t(i), item_t(i) + 3, p->items[i].t);
        std::copy(item_q(i), item_q(i) + 4, p->items[i].q);
    }
    return KT_OK;
}

} // namespace

extern "C" kt_status kt__actor_calibrate_ceres(kt__calib_problem *p)
{
    try {
        return run(p);
    } catch (const std::bad_alloc &) {
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "actor_calibrate: out of memory");
    } catch (const std::exception &e) {
        return kt_fail(KT_ERR_DEPENDENCY, "actor_calibrate: %s", e.what());
    } catch (...) {
        return kt_fail(KT_ERR_DEPENDENCY, "actor_calibrate: unknown exception");
    }
}
