/* capture/calib_select.c: choosing calibration views among many frames (calibrate_run.h
 * describes the rules) and the calibration over the chosen ones. */
#include "capture/calib_select.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "core/log.h"
#include "solver/math.h"

#define GRID_COLS 8
#define GRID_ROWS 6

static int grow(void **p, size_t *cap, size_t need, size_t elem)
{
    if (need <= *cap)
        return 1;
    size_t c = *cap ? *cap : 64;
    while (c < need)
        c *= 2;
    void *q = realloc(*p, c * elem);
    if (!q)
        return 0;
    *p = q;
    *cap = c;
    return 1;
}

kt_status kt__calib_pool_add(kt__calib_pool *pool, size_t input, size_t frame, const double *obj,
                             const double *uv, size_t n, double sharpness)
{
    size_t fcap = pool->cap, pcap = pool->points_cap;
    size_t fcap2 = fcap, pcap2 = pcap;
    if (!grow((void **)&pool->frames, &fcap, pool->count + 1, sizeof *pool->frames) ||
        !grow((void **)&pool->offset, &fcap2, pool->count + 1, sizeof *pool->offset) ||
        !grow((void **)&pool->obj, &pcap, pool->points + n, 3 * sizeof *pool->obj) ||
        !grow((void **)&pool->uv, &pcap2, pool->points + n, 2 * sizeof *pool->uv))
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "calibration: %zu frames", pool->count + 1);
    pool->cap = fcap;
    pool->points_cap = pcap;
    kt_calib_frame *f = &pool->frames[pool->count];
    memset(f, 0, sizeof *f);
    f->input = input;
    f->frame = frame;
    f->points = n;
    f->sharpness = sharpness;
    f->fate = KT_FRAME_NO_BOARD;
    pool->offset[pool->count] = pool->points;
    if (n > 0) {
        memcpy(pool->obj + 3 * pool->points, obj, 3 * n * sizeof *obj);
        memcpy(pool->uv + 2 * pool->points, uv, 2 * n * sizeof *uv);
    }
    pool->points += n;
    pool->count++;
    return KT_OK;
}

void kt__calib_pool_free(kt__calib_pool *pool)
{
    free(pool->frames);
    free(pool->offset);
    free(pool->obj);
    free(pool->uv);
    memset(pool, 0, sizeof *pool);
}

typedef struct feat {
    double cu, cv, scale, tilt, dir;
    uint64_t cells;
    int bin;
} feat;

/* Board tilt from the affine fit board -> image: for a weak-perspective view the singular
 * values are f s and f s cos(tilt), and the smaller one's image direction is the tilt's. */
static void features(const double *obj, const double *uv, size_t n, int w, int h, feat *f)
{
    double mx = 0, my = 0, mu = 0, mv = 0;
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    memset(f, 0, sizeof *f);
    for (size_t i = 0; i < n; ++i) {
        mx += obj[3 * i];
        my += obj[3 * i + 1];
        mu += uv[2 * i];
        mv += uv[2 * i + 1];
        x0 = fmin(x0, uv[2 * i]);
        x1 = fmax(x1, uv[2 * i]);
        y0 = fmin(y0, uv[2 * i + 1]);
        y1 = fmax(y1, uv[2 * i + 1]);
        int cx = (int)floor((uv[2 * i] + 0.5) * GRID_COLS / w), cy = (int)floor((uv[2 * i + 1] + 0.5) * GRID_ROWS / h);
        if (cx >= 0 && cy >= 0 && cx < GRID_COLS && cy < GRID_ROWS)
            f->cells |= (uint64_t)1 << (cy * GRID_COLS + cx);
    }
    mx /= (double)n; my /= (double)n; mu /= (double)n; mv /= (double)n;
    double M[4] = {0}, N[4] = {0};
    for (size_t i = 0; i < n; ++i) {
        const double X = obj[3 * i] - mx, Y = obj[3 * i + 1] - my;
        const double U = uv[2 * i] - mu, V = uv[2 * i + 1] - mv;
        M[0] += U * X; M[1] += U * Y; M[2] += V * X; M[3] += V * Y;
        N[0] += X * X; N[1] += X * Y; N[3] += Y * Y;
    }
    N[2] = N[1];
    const double det = N[0] * N[3] - N[1] * N[2];
    f->cu = mu / w;
    f->cv = mv / h;
    f->scale = sqrt(fmax((x1 - x0) * (y1 - y0), 0.0)) / w;
    if (fabs(det) < 1e-300)
        return;
    const double A[4] = {(M[0] * N[3] - M[1] * N[2]) / det, (-M[0] * N[1] + M[1] * N[0]) / det,
                         (M[2] * N[3] - M[3] * N[2]) / det, (-M[2] * N[1] + M[3] * N[0]) / det};
    /* Position and scale of the board itself, not of the part found: where the affine fit
     * puts the board origin, and its pixels per metre. A partly seen AprilGrid held still
     * gives a different subset of tags from frame to frame, which moves the centroid and
     * the bounding box of the points but not these. */
    f->cu = (mu - A[0] * mx - A[1] * my) / w;
    f->cv = (mv - A[2] * mx - A[3] * my) / h;
    f->scale = sqrt(fabs(A[0] * A[3] - A[1] * A[2])) / w;
    /* A A^T = [[p, q], [q, r]] */
    const double p = A[0] * A[0] + A[1] * A[1], q = A[0] * A[2] + A[1] * A[3],
                 r = A[2] * A[2] + A[3] * A[3];
    const double mean = 0.5 * (p + r), dev = sqrt(0.25 * (p - r) * (p - r) + q * q);
    const double s1 = sqrt(mean + dev), s2 = sqrt(fmax(mean - dev, 0.0));
    f->tilt = s1 > 0.0 ? acos(fmin(s2 / s1, 1.0)) : 0.0;
    /* eigenvector of the smaller eigenvalue mean - dev */
    f->dir = 0.5 * atan2(2.0 * q, p - r) + 0.5 * KT_PI;
    const double deg = f->tilt * 180.0 / KT_PI;
    const int level = deg < 10.0 ? 0 : deg < 25.0 ? 1 : deg < 40.0 ? 2 : 3;
    int d = (int)floor(fmod(f->dir + 2.0 * KT_PI, KT_PI) / (KT_PI / 4.0));
    d = d < 0 ? 0 : d > 3 ? 3 : d;
    f->bin = level == 0 ? 0 : 1 + (level - 1) * 4 + d;
}

static int popcount64(uint64_t x)
{
    int n = 0;
    for (; x; x &= x - 1)
        ++n;
    return n;
}

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int near_duplicate(const feat *a, const feat *b)
{
    return hypot(a->cu - b->cu, a->cv - b->cv) < 0.02 &&
           fabs(a->scale - b->scale) < 0.05 * fmax(a->scale, b->scale) &&
           fabs(a->tilt - b->tilt) < 3.0 * KT_PI / 180.0;
}

kt_status kt__calib_select_and_calibrate(const kt__calib_pool *pool, int width, int height,
                                         size_t max_views, int always_select,
                                         const kt_calib_points_options *po, kt_camera *camera,
                                         kt_calibrate_report *report)
{
    const size_t n = pool->count;
    kt_calib_frame *fr = calloc(n ? n : 1, sizeof *fr);
    feat *ft = calloc(n ? n : 1, sizeof *ft);
    double *sh = calloc(n ? n : 1, sizeof *sh);
    size_t *chosen = calloc(n ? n : 1, sizeof *chosen);
    kt_calib_points *views = calloc(n ? n : 1, sizeof *views);
    kt_status s = KT_OK;
    if (!fr || !ft || !sh || !chosen || !views) {
        s = kt_fail(KT_ERR_OUT_OF_MEMORY, "calibration: %zu frames", n);
        goto done;
    }
    memcpy(fr, pool->frames, n * sizeof *fr);
    size_t cand = 0;
    for (size_t i = 0; i < n; ++i)
        if (fr[i].points > 0) {
            features(pool->obj + 3 * pool->offset[i], pool->uv + 2 * pool->offset[i], fr[i].points,
                     width, height, &ft[i]);
            fr[i].tilt = ft[i].tilt;
            sh[cand++] = fr[i].sharpness;
            fr[i].fate = KT_FRAME_NOT_CHOSEN;
        }
    size_t nchosen = 0;
    if (cand <= max_views && !always_select) {
        for (size_t i = 0; i < n; ++i)
            if (fr[i].points > 0)
                chosen[nchosen++] = i;
    } else if (cand > 0) {
        qsort(sh, cand, sizeof *sh, cmp_double);
        const double med = cand % 2 ? sh[cand / 2] : 0.5 * (sh[cand / 2 - 1] + sh[cand / 2]);
        double max_sharp = 0.0;
        for (size_t i = 0; i < n; ++i)
            if (fr[i].points > 0) {
                if (fr[i].sharpness < 0.5 * med)
                    fr[i].fate = KT_FRAME_BLURRED;
                max_sharp = fmax(max_sharp, fr[i].sharpness);
            }
        uint64_t covered = 0;
        uint32_t bins = 0;
        while (nchosen < max_views) {
            double best = -1.0;
            size_t bi = 0;
            for (size_t i = 0; i < n; ++i) {
                if (fr[i].fate != KT_FRAME_NOT_CHOSEN)
                    continue;
                for (size_t c = 0; c < nchosen; ++c)
                    if (near_duplicate(&ft[i], &ft[chosen[c]])) {
                        fr[i].fate = KT_FRAME_DUPLICATE;
                        fr[i].duplicate_of = chosen[c];
                        break;
                    }
                if (fr[i].fate != KT_FRAME_NOT_CHOSEN)
                    continue;
                const int add = popcount64(ft[i].cells & ~covered);
                const int newbin = !(bins & (1u << ft[i].bin));
                const double score = 100.0 * add + 50.0 * newbin +
                                     (max_sharp > 0 ? fr[i].sharpness / max_sharp : 0.0);
                if (score > best) {
                    best = score;
                    bi = i;
                }
            }
            if (best < 0.0)
                break;
            fr[bi].fate = KT_FRAME_SELECTED;
            fr[bi].new_cells = (size_t)popcount64(ft[bi].cells & ~covered);
            covered |= ft[bi].cells;
            bins |= 1u << ft[bi].bin;
            chosen[nchosen++] = bi;
        }
    }
    for (size_t c = 0; c < nchosen; ++c) {
        const size_t i = chosen[c];
        fr[i].fate = KT_FRAME_SELECTED;
        views[c] = (kt_calib_points){pool->obj + 3 * pool->offset[i], pool->uv + 2 * pool->offset[i],
                                     fr[i].points};
    }
    if (nchosen < KT_CALIB_MIN_VIEWS) {
        size_t blurred = 0, dup = 0;
        for (size_t i = 0; i < n; ++i) {
            blurred += fr[i].fate == KT_FRAME_BLURRED;
            dup += fr[i].fate == KT_FRAME_DUPLICATE;
        }
        if (cand == 0)
            s = kt_fail(KT_ERR_DEGENERATE,
                        "calibration: the board was not found in any of the %zu frames (check the "
                        "board spec: size, rows and columns, first id)",
                        n);
        else
            s = kt_fail(KT_ERR_DEGENERATE,
                        "calibration: the board was found in %zu of %zu frames but only %zu distinct "
                        "views were usable (%zu blurred, %zu near-duplicates of a chosen view), at "
                        "least %d needed: move or tilt the board between views",
                        cand, n, nchosen, blurred, dup, KT_CALIB_MIN_VIEWS);
        goto done;
    }
    kt_calib_points_result r;
    s = kt_calibrate_points(views, nchosen, width, height, po, &r);
    if (s != KT_OK)
        goto done;
    for (size_t c = 0; c < nchosen; ++c) {
        fr[chosen[c]].rms = r.view_rms[c];
        if (r.rejected[c])
            fr[chosen[c]].fate = KT_FRAME_REJECTED;
    }
    *camera = r.camera;
    memset(report, 0, sizeof *report);
    report->frames = fr;
    fr = NULL;
    report->frame_count = n;
    report->candidates = cand;
    report->selected = nchosen - r.rejected_count;
    report->rejected = r.rejected_count;
    report->coverage = r.coverage;
    report->rounds = r.rounds;
    for (size_t i = 0; i < n; ++i)
        report->foreign_tags += report->frames[i].foreign_tags;
    KT_LOG_INFO("calibration: %zu frames, board in %zu, %zu views used, %zu rejected, coverage "
                "%.0f %%, rms %.3f px",
                n, cand, report->selected, report->rejected, 100.0 * r.coverage, r.camera.rms);
    kt_calib_points_result_free(&r);
done:
    free(fr);
    free(ft);
    free(sh);
    free(chosen);
    free(views);
    return s;
}
