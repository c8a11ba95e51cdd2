/* capture/aprilgrid_refine.c: re-fitting an AprilGrid tag's corners from the middle of its
 * edges (aprilgrid.h, kt__aprilgrid_refine_quad).
 *
 * Why: each tag corner of an AprilGrid touches a black corner square. AprilTag 3 segments
 * the thresholded image into connected blobs and fits a quad to each blob's boundary
 * (Wang and Olson, "AprilTag 2: Efficient and robust fiducial detection", IROS 2016); where
 * a tag and its corner squares join into one blob the fitted corners are pulled out
 * towards the squares, by up to a quarter of the tag's edge on rendered hand-held views
 * (tests/capture/test_calibrate_video.c measured 5-15 px on 40 px tags). Its own
 * refine_edges step samples the whole edge, squares included. Here every edge is
 * re-located only over its middle 60 %, where the white gap lies outside the black
 * border and no square is near: the strongest dark-to-light step along the outward normal
 * at a few dozen stations, a total-least-squares line through them, and the corners
 * re-made as the intersections of neighbouring lines (the "fit lines, intersect" corner
 * of checkerboard and ARToolKit-style marker detectors). Two passes, the second with a
 * narrower search around the first's lines.
 */
#include "capture/aprilgrid.h"

#include <math.h>

/* Bilinear sample of the gray image at (x, y), pixel centres on integers; clamped. */
static double sample(const kt_image *img, double x, double y)
{
    if (x < 0.0) x = 0.0;
    if (y < 0.0) y = 0.0;
    if (x > img->width - 1.001) x = img->width - 1.001;
    if (y > img->height - 1.001) y = img->height - 1.001;
    const int x0 = (int)x, y0 = (int)y;
    const double fx = x - x0, fy = y - y0;
    const uint8_t *r0 = img->buf + (size_t)y0 * img->stride + x0, *r1 = r0 + img->stride;
    return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
}

#define STATIONS_MAX 32
#define STEP 0.5

/* Fits the line of edge a -> b (outward normal away from `centre`), searching +-range px.
 * Returns 0 when too few stations found a step. Line: point p, unit direction d. */
static int fit_edge(const kt_image *img, const double a[2], const double b[2], const double centre[2],
                    double range, double p[2], double d[2])
{
    const double ex = b[0] - a[0], ey = b[1] - a[1], len = hypot(ex, ey);
    if (!(len > 4.0))
        return 0;
    const double tx = ex / len, ty = ey / len;
    double nx = ty, ny = -tx;
    if (nx * (0.5 * (a[0] + b[0]) - centre[0]) + ny * (0.5 * (a[1] + b[1]) - centre[1]) < 0.0) {
        nx = -nx;
        ny = -ny;
    }
    int stations = (int)(len / 2.0);
    stations = stations < 4 ? 4 : stations > STATIONS_MAX ? STATIONS_MAX : stations;
    double px[STATIONS_MAX], py[STATIONS_MAX];
    int n = 0;
    const int steps = (int)ceil(range / STEP);
    for (int k = 0; k < stations; ++k) {
        const double t = 0.2 + 0.6 * (k + 0.5) / stations;
        const double ox = a[0] + t * ex, oy = a[1] + t * ey;
        double best = 0.0, prev2 = 0.0, prev = 0.0, at = 0.0;
        double dm = 0.0, dp = 0.0;
        int found = 0;
        for (int i = -steps; i <= steps; ++i) {
            const double s = i * STEP;
            /* central difference across the station, outward positive: dark inside, white outside */
            const double g = sample(img, ox + (s + 0.5) * nx, oy + (s + 0.5) * ny) -
                             sample(img, ox + (s - 0.5) * nx, oy + (s - 0.5) * ny);
            if (i > -steps + 1 && prev > best && prev >= g && prev >= prev2) {
                best = prev;
                at = s - STEP;
                dm = prev2;
                dp = g;
                found = 1;
            }
            prev2 = prev;
            prev = g;
        }
        /* a step of at least 20 gray levels a pixel: a black border against white paper */
        if (!found || best < 20.0)
            continue;
        const double den = dm - 2.0 * best + dp;
        const double off = den < 0.0 ? 0.5 * (dm - dp) / den * STEP : 0.0;
        px[n] = ox + (at + off) * nx;
        py[n] = oy + (at + off) * ny;
        ++n;
    }
    if (n < 4 || n < stations / 2)
        return 0;
    double mx = 0.0, my = 0.0;
    for (int i = 0; i < n; ++i) {
        mx += px[i];
        my += py[i];
    }
    mx /= n;
    my /= n;
    double sxx = 0.0, sxy = 0.0, syy = 0.0;
    for (int i = 0; i < n; ++i) {
        const double u = px[i] - mx, v = py[i] - my;
        sxx += u * u;
        sxy += u * v;
        syy += v * v;
    }
    /* principal direction of the scatter: the total-least-squares line */
    const double ang = 0.5 * atan2(2.0 * sxy, sxx - syy);
    p[0] = mx;
    p[1] = my;
    d[0] = cos(ang);
    d[1] = sin(ang);
    return 1;
}

int kt__aprilgrid_refine_quad(const kt_image *img, double c[4][2])
{
    double q[4][2];
    for (int i = 0; i < 4; ++i) {
        q[i][0] = c[i][0];
        q[i][1] = c[i][1];
    }
    double edge = 0.0;
    for (int i = 0; i < 4; ++i)
        edge += 0.25 * hypot(q[(i + 1) & 3][0] - q[i][0], q[(i + 1) & 3][1] - q[i][1]);
    for (int pass = 0; pass < 2; ++pass) {
        const double range = fmax(2.0, (pass == 0 ? 0.15 : 0.06) * edge);
        double centre[2] = {0.0, 0.0};
        for (int i = 0; i < 4; ++i) {
            centre[0] += 0.25 * q[i][0];
            centre[1] += 0.25 * q[i][1];
        }
        double lp[4][2], ld[4][2];
        for (int e = 0; e < 4; ++e)
            if (!fit_edge(img, q[e], q[(e + 1) & 3], centre, range, lp[e], ld[e]))
                return 0;
        double r[4][2];
        for (int i = 0; i < 4; ++i) {
            /* corner i joins edge i-1 (corner i-1 -> i) and edge i (i -> i+1) */
            const int a = (i + 3) & 3, b = i;
            const double det = ld[a][0] * (-ld[b][1]) - ld[a][1] * (-ld[b][0]);
            if (fabs(det) < 0.05) /* nearly parallel: not a quad */
                return 0;
            const double rx = lp[b][0] - lp[a][0], ry = lp[b][1] - lp[a][1];
            const double s = (rx * (-ld[b][1]) - ry * (-ld[b][0])) / det;
            r[i][0] = lp[a][0] + s * ld[a][0];
            r[i][1] = lp[a][1] + s * ld[a][1];
            /* the detector's corner is off by a fraction of the edge, never more */
            if (hypot(r[i][0] - c[i][0], r[i][1] - c[i][1]) > 0.3 * edge)
                return 0;
        }
        for (int i = 0; i < 4; ++i) {
            q[i][0] = r[i][0];
            q[i][1] = r[i][1];
        }
    }
    for (int i = 0; i < 4; ++i) {
        c[i][0] = q[i][0];
        c[i][1] = q[i][1];
    }
    return 1;
}
