/* capture/extrinsics_offsets.c: the frame-offset search of the extrinsics solve
 * (extrinsics.h, kt_extrinsics_options.estimate_offsets): each camera's integer shift
 * scored by how well the relative pose to the cameras already fixed predicts its own views. */
#include "capture/extrinsics_internal.h"

#include <math.h>
#include <stdlib.h>

/* Sum of squared pixel errors of a view's observations under cam_from_board, and how
 * many there are; a point that does not project counts 1e6 px (a score, never a report). */
static double view_sq_error(const kt__ext_ctx *x, const kt__ext_view *w, kt_xform cam_from_board)
{
    const kt_extrinsics_input *in = x->in;
    double sum = 0.0;
    for (size_t k = 0; k < w->count; ++k) {
        const kt_board_observation *b = &in->observations[x->order[w->first + k]];
        double uv[2];
        if (!kt_camera_project_camera(&in->cameras[w->camera], kt_xform_point(cam_from_board, in->board_points[b->point]),
                                      uv, NULL))
            sum += 1e12;
        else
            sum += (uv[0] - b->px[0]) * (uv[0] - b->px[0]) + (uv[1] - b->px[1]) * (uv[1] - b->px[1]);
    }
    return sum;
}

kt_status kt__ext_search_offsets(kt__ext_ctx *x, kt__ext_scratch *sc, kt_extrinsics_camera_report *rep)
{
    size_t nc = x->in->camera_count;
    bool *fixed = calloc(nc, sizeof(bool));
    if (fixed == NULL)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "extrinsics: out of memory");
    fixed[0] = true;
    for (size_t round = 1; round < nc; ++round) {
        double best = INFINITY;
        size_t best_c = 0;
        int64_t best_s = 0;
        for (size_t c = 1; c < nc; ++c) {
            if (fixed[c])
                continue;
            for (int64_t sh = -x->s.max_offset; sh <= x->s.max_offset; ++sh) {
                x->shift[c] = sh;
                size_t ne = 0;
                for (size_t d = 0; d < nc; ++d) {
                    if (!fixed[d])
                        continue;
                    size_t n = kt__ext_pair_samples(x, c, d, sc->samples, sc->pairs, sc->cap);
                    if (n == 0)
                        continue;
                    kt_xform c_from_d = kt__ext_robust_average(sc->samples, n, sc->d);
                    for (size_t k = 0; k < n; ++k) {
                        const kt__ext_view *vc = &x->views[sc->pairs[k][0]], *vd = &x->views[sc->pairs[k][1]];
                        double e = view_sq_error(x, vc, kt_xform_mul(c_from_d, vd->cam_from_board));
                        sc->errs[ne++] = sqrt(e / (double)vc->count);
                    }
                }
                if (ne < x->s.min_shared)
                    continue;
                qsort(sc->errs, ne, sizeof(double), kt__ext_cmp_double);
                double score = ne % 2 ? sc->errs[ne / 2] : 0.5 * (sc->errs[ne / 2 - 1] + sc->errs[ne / 2]);
                if (score < best)
                    best = score, best_c = c, best_s = sh;
            }
            x->shift[c] = 0;
        }
        if (best_c == 0)
            break; /* the rest share nothing with the fixed cameras: the tree check names them */
        fixed[best_c] = true;
        x->shift[best_c] = best_s;
        rep[best_c].offset_shift = best_s;
        rep[best_c].offset_score = best;
    }
    free(fixed);
    return KT_OK;
}
