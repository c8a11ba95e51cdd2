/* retarget/actor_solve.h: the per-frame actor solve (DESIGN.md, "the solver"): the
 * actor's pose at every frame from bound marker tracks (actor.h), by over-determined
 * weighted least squares with the IK job (solver/ik.h).
 *
 * Terms per frame:
 *   - a position target per bound marker with a valid sample, weight
 *     confidence / sigma^2, sigma = the sample's std_dev when given, else
 *     options.position_sigma (a sample with confidence 0 is skipped);
 *   - an orientation target per tag whose sample has an orientation, weight
 *     confidence / orientation_sigma^2;
 *   - a temporal prior toward the previous frame's solution (prior_weight per DoF, on
 *     squared radians / metres) and a natural-pose prior toward the rest pose
 *     (natural_weight per DoF), which keep unobserved DoFs (twist of a limb seen by one
 *     marker) steady instead of free.
 * Robustness: iteratively reweighted least squares (IRLS; Holland and Welsch 1977,
 * "Robust regression using iteratively reweighted least-squares"): after a plain solve,
 * each target's weight is multiplied by the Cauchy (default) or Huber weight of its
 * residual at the last solution, w(r) = 1 / (1 + (r/c)^2) (Cauchy) or min(1, c/r) (Huber),
 * c = robust_scale (metres; robust_orientation_scale for orientation rows), and the
 * frame is solved again from there, for robust_passes passes. A 20 cm outlier then
 * keeps about 1 % of its weight with c = 2 cm. The reported marker figures are
 * unweighted distances over the markers used, as OpenSim's IK reports them.
 *
 * Every frame starts from the previous frame's solution (warm start); the first frame
 * from the rest pose, which kt_ik's top-down seed (ik.h) lifts to the markers. A frame
 * with fewer than min_markers usable position samples keeps the previous pose and is
 * reported unsolved (used < min_markers, converged 0). The solver allocates only at
 * creation; kt_actor_solver_frame allocates nothing.
 */
#ifndef KT_RETARGET_ACTOR_SOLVE_H
#define KT_RETARGET_ACTOR_SOLVE_H

#include <stddef.h>

#include "capture/tracks.h"
#include "core/status.h"
#include "retarget/actor.h"
#include "solver/ik.h"
#include "solver/motion.h"
#include "solver/skeleton.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum kt_actor_robust {
    KT_ACTOR_ROBUST_DEFAULT = 0, /* Cauchy */
    KT_ACTOR_ROBUST_NONE,
    KT_ACTOR_ROBUST_HUBER,
    KT_ACTOR_ROBUST_CAUCHY
} kt_actor_robust;

/* A zeroed struct means the defaults given here. */
typedef struct kt_actor_solve_options {
    double position_sigma;           /* 0: 0.01 m */
    double orientation_sigma;        /* 0: 0.05 rad */
    double prior_weight;             /* 0: 10 (per DoF); < 0 disables the temporal prior */
    double natural_weight;           /* 0: 0.01 (per DoF); < 0 disables the natural-pose prior */
    kt_actor_robust robust;          /* default Cauchy */
    double robust_scale;             /* 0: 0.02 m */
    double robust_orientation_scale; /* 0: 0.15 rad */
    int robust_passes;               /* 0: 3 reweighted passes after the plain solve */
    size_t min_markers;              /* 0: 3 */
    kt_ik_options ik;                /* per solve; zero: ik.h's defaults (max_iterations 0: 50) */
    /* Optional: kt_actor_solve_clip calls it after every frame (done frames of total),
     * e.g. to drive a core/progress.h bar. */
    void (*progress)(void *user, size_t done, size_t total);
    void *progress_user;
} kt_actor_solve_options;

/* What one frame's solve did (OpenSim's IK reports the same per frame). */
typedef struct kt_actor_frame_report {
    size_t used;          /* position samples used */
    size_t orientations;  /* orientation samples used */
    size_t downweighted;  /* targets whose robust weight ended below 0.5 */
    double marker_rms;    /* m, over the position samples used, unweighted */
    double marker_max;    /* m */
    size_t worst;         /* binding item with marker_max; (size_t)-1 when none */
    const char *worst_name; /* the binding's name of `worst` (borrowed), "" when none */
    double orientation_rms; /* rad, over the orientation samples used */
    int iterations;       /* IK iterations over all passes */
    int converged;        /* the last pass converged (ik.h) and the frame was solved */
} kt_actor_frame_report;

typedef struct kt_actor_solve_summary {
    size_t frames;
    size_t solved;          /* frames with enough markers */
    size_t converged;
    double rms_mean;        /* mean over solved frames of marker_rms */
    double rms_max;         /* max over solved frames of marker_rms */
    double marker_max;      /* max over solved frames of marker_max */
    size_t worst_frame;     /* frame of marker_max */
    const char *worst_name; /* marker of marker_max (borrowed from the binding) */
    double seconds;         /* wall time of the solve */
} kt_actor_solve_summary;

typedef struct kt_actor_solver kt_actor_solver;

/* A solver for `skel` and `binding` (both borrowed; they must outlive it; the binding's
 * local poses are read at every frame, so kt_actor_binding_update takes effect).
 * KT_ERR_INVALID_ARG for NULLs, bad options (negative sigmas, scales, passes; the detail
 * names the field) or a binding joint out of range. */
kt_status kt_actor_solver_create(const kt_skeleton *skel, const kt_actor_binding *binding,
                                 const kt_actor_solve_options *options, kt_actor_solver **out);
void kt_actor_solver_destroy(kt_actor_solver *s);

/* Solves one frame of `tracks` (the binding's tracks). params [param_count]: in, the
 * warm start; out, the solution. prior: the temporal prior's pose (NULL: none this
 * frame). KT_ERR_INVALID_ARG for a frame out of range or a track index beyond the
 * tracks. No allocation. */
kt_status kt_actor_solver_frame(kt_actor_solver *s, const kt_marker_tracks *tracks, size_t frame, double *params,
                                const double *prior, kt_actor_frame_report *report);

/* Solves every frame in order (warm start and prior from the previous frame) into a new
 * clip on a copy of skel at the tracks' frame rate. reports: optional [frame_count]. */
kt_status kt_actor_solve_clip(const kt_skeleton *skel, const kt_actor_binding *binding,
                              const kt_marker_tracks *tracks, const kt_actor_solve_options *options,
                              kt_motion **out, kt_actor_frame_report *reports, kt_actor_solve_summary *summary);

#ifdef __cplusplus
}
#endif

#endif
