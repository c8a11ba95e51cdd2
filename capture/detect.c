/* capture/detect.c: the only kinetag file that includes AprilTag headers (capture/detect.h).
 *
 * The library's weak spots this layer covers (AprilTag 3.3, apriltag.c):
 *   - quick_decode_init() calls exit() when the decode table allocation fails, and sizes it
 *     in an int: we compute the size first and refuse tables over
 *     KT_TAG_DECODE_TABLE_MAX_BYTES.
 *   - With quad_decimate 1 and quad_sigma != 0 the blur runs in place on the caller's image:
 *     we hand the library a detector-owned copy then.
 *   - A family instance must not be shared between detectors: each detector creates its own.
 */
#include "capture/detect.h"

#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <apriltag.h>
#include <tag16h5.h>
#include <tag25h9.h>
#include <tag36h10.h>
#include <tag36h11.h>
#include <tagCircle21h7.h>
#include <tagCircle49h12.h>
#include <tagCustom48h12.h>
#include <tagStandard41h12.h>
#include <tagStandard52h13.h>

typedef struct kt__tag_family_entry {
    const char *name;
    apriltag_family_t *(*create)(void);
    void (*destroy)(apriltag_family_t *);
} kt__tag_family_entry;

/* The library declares its creators with empty parameter lists "()"; these wrappers give
 * them prototypes. */
#define KT__FAMILY(n)                                               \
    static apriltag_family_t *kt__create_##n(void) { return n##_create(); } \
    static void kt__destroy_##n(apriltag_family_t *f) { n##_destroy(f); }
KT__FAMILY(tag36h11)
KT__FAMILY(tag36h10)
KT__FAMILY(tag25h9)
KT__FAMILY(tag16h5)
KT__FAMILY(tagStandard41h12)
KT__FAMILY(tagStandard52h13)
KT__FAMILY(tagCircle21h7)
KT__FAMILY(tagCircle49h12)
KT__FAMILY(tagCustom48h12)
#undef KT__FAMILY

#define KT__ENTRY(n) {#n, kt__create_##n, kt__destroy_##n}
static const kt__tag_family_entry kt__families[] = {
    KT__ENTRY(tag36h11),         KT__ENTRY(tag36h10),       KT__ENTRY(tag25h9),
    KT__ENTRY(tag16h5),          KT__ENTRY(tagStandard41h12), KT__ENTRY(tagStandard52h13),
    KT__ENTRY(tagCircle21h7),    KT__ENTRY(tagCircle49h12), KT__ENTRY(tagCustom48h12),
};
#undef KT__ENTRY
#define KT__FAMILY_COUNT (sizeof kt__families / sizeof kt__families[0])

/* AprilTag's struct quick_decode_entry: uint64 code, uint16 id, two uint8, padded to 16. */
#define KT__DECODE_ENTRY_BYTES 16u

struct kt_tag_detector {
    kt_tag_detector_options opts; /* defaults filled in; family points into kt__families */
    const kt__tag_family_entry *entry;
    apriltag_family_t *family;
    apriltag_detector_t *td;
    kt_tag_detection *results;    /* [results_cap] */
    size_t results_cap;
    uint8_t *scratch;             /* [scratch_cap], the copy blurred in place by the library */
    size_t scratch_cap;
};

size_t kt_tag_family_count(void) { return KT__FAMILY_COUNT; }

const char *kt_tag_family_name(size_t i) { return i < KT__FAMILY_COUNT ? kt__families[i].name : NULL; }

static const kt__tag_family_entry *kt__find_family(const char *name)
{
    for (size_t i = 0; i < KT__FAMILY_COUNT; ++i)
        if (strcmp(kt__families[i].name, name) == 0)
            return &kt__families[i];
    return NULL;
}

/* Options with the zero-means-default fields resolved; no range checks. */
static kt_tag_detector_options kt__resolve(const kt_tag_detector_options *in)
{
    kt_tag_detector_options o = {0};
    if (in)
        o = *in;
    if (!o.family || !o.family[0])
        o.family = "tag36h11";
    if (o.quad_decimate == 0.0)
        o.quad_decimate = KT_TAG_QUAD_DECIMATE_DEFAULT;
    if (o.refine_edges == KT_TAG_SWITCH_DEFAULT)
        o.refine_edges = KT_TAG_SWITCH_ON;
    if (o.decode_sharpening == 0.0)
        o.decode_sharpening = KT_TAG_SHARPENING_DEFAULT;
    if (o.nthreads == 0)
        o.nthreads = 1;
    if (o.max_hamming == 0)
        o.max_hamming = KT_TAG_MAX_HAMMING_DEFAULT;
    o.debug = o.debug != 0;
    return o;
}

/* Bytes of AprilTag's quick-decode table: every code with up to `bits` flipped bits, the
 * count of ordered bit tuples as the library counts them, times 3 for its open hashing. */
static double kt__decode_table_bytes(uint32_t ncodes, uint32_t nbits, int bits)
{
    double n = nbits, per_code = 1.0;
    if (bits >= 1)
        per_code += n;
    if (bits >= 2)
        per_code += n * (n - 1.0);
    if (bits >= 3)
        per_code += n * (n - 1.0) * (n - 2.0);
    return 3.0 * per_code * (double)ncodes * KT__DECODE_ENTRY_BYTES;
}

static kt_status kt__check_ranges(const kt_tag_detector_options *o)
{
    if (!isfinite(o->quad_decimate) || o->quad_decimate < 1.0 ||
        o->quad_decimate > KT_TAG_QUAD_DECIMATE_MAX)
        return kt_fail(KT_ERR_INVALID_ARG, "tag detector: quad_decimate %g, expected 0 (default) or 1..%g",
                       o->quad_decimate, KT_TAG_QUAD_DECIMATE_MAX);
    if (!isfinite(o->quad_sigma) || fabs(o->quad_sigma) > 100.0)
        return kt_fail(KT_ERR_INVALID_ARG, "tag detector: quad_sigma %g, expected finite, |sigma| <= 100",
                       o->quad_sigma);
    if (o->refine_edges != KT_TAG_SWITCH_ON && o->refine_edges != KT_TAG_SWITCH_OFF)
        return kt_fail(KT_ERR_INVALID_ARG, "tag detector: refine_edges %d, expected a kt_tag_switch",
                       (int)o->refine_edges);
    if (o->decode_sharpening != KT_TAG_SHARPENING_NONE &&
        (!isfinite(o->decode_sharpening) || o->decode_sharpening <= 0.0 || o->decode_sharpening > 100.0))
        return kt_fail(KT_ERR_INVALID_ARG,
                       "tag detector: decode_sharpening %g, expected 0 (default), KT_TAG_SHARPENING_NONE or (0, 100]",
                       o->decode_sharpening);
    if (o->nthreads < 1 || o->nthreads > KT_TAG_THREADS_MAX)
        return kt_fail(KT_ERR_INVALID_ARG, "tag detector: nthreads %d, expected 0 (default) or 1..%d",
                       o->nthreads, KT_TAG_THREADS_MAX);
    if (o->max_hamming != KT_TAG_MAX_HAMMING_NONE &&
        (o->max_hamming < 1 || o->max_hamming > KT_TAG_MAX_HAMMING_LIMIT))
        return kt_fail(KT_ERR_INVALID_ARG,
                       "tag detector: max_hamming %d, expected 0 (default), KT_TAG_MAX_HAMMING_NONE or 1..%d",
                       o->max_hamming, KT_TAG_MAX_HAMMING_LIMIT);
    return KT_OK;
}

static int kt__bits_corrected(const kt_tag_detector_options *o)
{
    return o->max_hamming == KT_TAG_MAX_HAMMING_NONE ? 0 : o->max_hamming;
}

static kt_status kt__check_table(const kt_tag_detector_options *o, const apriltag_family_t *fam)
{
    int bits = kt__bits_corrected(o);
    double bytes = kt__decode_table_bytes(fam->ncodes, fam->nbits, bits);
    double entries = bytes / KT__DECODE_ENTRY_BYTES;
    if (fam->ncodes >= 65536 || entries > (double)INT_MAX || bytes > (double)KT_TAG_DECODE_TABLE_MAX_BYTES)
        return kt_fail(KT_ERR_INVALID_ARG,
                       "tag detector: %s with max_hamming %d needs a %.0f MiB decode table, limit %.0f MiB; "
                       "lower max_hamming",
                       o->family, bits, bytes / 1048576.0, (double)KT_TAG_DECODE_TABLE_MAX_BYTES / 1048576.0);
    return KT_OK;
}

static kt_status kt__unknown_family(const char *name)
{
    char known[512] = "";
    size_t len = 0;
    for (size_t i = 0; i < KT__FAMILY_COUNT && len + 32 < sizeof known; ++i) {
        size_t n = strlen(kt__families[i].name);
        if (i) {
            memcpy(known + len, ", ", 2);
            len += 2;
        }
        memcpy(known + len, kt__families[i].name, n);
        len += n;
        known[len] = '\0';
    }
    return kt_fail(KT_ERR_NOT_FOUND, "tag detector: unknown family \"%s\", expected one of %s", name, known);
}

kt_status kt_tag_detector_options_validate(const kt_tag_detector_options *opts)
{
    kt_tag_detector_options o = kt__resolve(opts);
    const kt__tag_family_entry *e = kt__find_family(o.family);
    if (!e)
        return kt__unknown_family(o.family);
    kt_status s = kt__check_ranges(&o);
    if (s != KT_OK)
        return s;
    apriltag_family_t *fam = e->create();
    if (!fam)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "tag detector: creating family %s", e->name);
    s = kt__check_table(&o, fam);
    e->destroy(fam);
    return s;
}

kt_status kt_tag_detector_create(const kt_tag_detector_options *opts, kt_tag_detector **out)
{
    if (!out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_tag_detector_create: out is NULL");
    kt_tag_detector_options o = kt__resolve(opts);
    const kt__tag_family_entry *e = kt__find_family(o.family);
    if (!e)
        return kt__unknown_family(o.family);
    kt_status s = kt__check_ranges(&o);
    if (s != KT_OK)
        return s;
    o.family = e->name; /* the caller's string is borrowed only during create */

    kt_tag_detector *det = calloc(1, sizeof *det);
    if (!det)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_tag_detector_create: detector");
    det->opts = o;
    det->entry = e;
    det->family = e->create();
    if (!det->family) {
        free(det);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_tag_detector_create: family %s", e->name);
    }
    s = kt__check_table(&o, det->family);
    if (s != KT_OK) {
        kt_tag_detector_destroy(det);
        return s;
    }
    det->td = apriltag_detector_create();
    if (!det->td) {
        kt_tag_detector_destroy(det);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_tag_detector_create: AprilTag detector");
    }
    det->td->quad_decimate = (float)o.quad_decimate;
    det->td->quad_sigma = (float)o.quad_sigma;
    det->td->refine_edges = o.refine_edges == KT_TAG_SWITCH_ON;
    det->td->decode_sharpening = o.decode_sharpening == KT_TAG_SHARPENING_NONE ? 0.0 : o.decode_sharpening;
    det->td->nthreads = o.nthreads;
    det->td->debug = o.debug != 0;
    apriltag_detector_add_family_bits(det->td, det->family, kt__bits_corrected(&o));
    *out = det;
    return KT_OK;
}

void kt_tag_detector_destroy(kt_tag_detector *det)
{
    if (!det)
        return;
    /* The library's destroy drops the family's decode table but not the family itself. */
    if (det->td)
        apriltag_detector_destroy(det->td);
    if (det->family)
        det->entry->destroy(det->family);
    free(det->results);
    free(det->scratch);
    free(det);
}

kt_tag_detector_options kt_tag_detector_get_options(const kt_tag_detector *det)
{
    kt_tag_detector_options o = {0};
    return det ? det->opts : kt__resolve(&o);
}

static int kt__cmp_detection(const void *pa, const void *pb)
{
    const kt_tag_detection *a = pa, *b = pb;
    if (a->id != b->id)
        return a->id < b->id ? -1 : 1;
    for (int i = 0; i < 4; ++i)
        for (int k = 0; k < 2; ++k)
            if (a->corners[i][k] != b->corners[i][k])
                return a->corners[i][k] < b->corners[i][k] ? -1 : 1;
    return 0;
}

static kt_status kt__reserve(kt_tag_detector *det, size_t n)
{
    if (n <= det->results_cap)
        return KT_OK;
    size_t cap = det->results_cap ? det->results_cap : 16;
    while (cap < n)
        cap *= 2;
    kt_tag_detection *r = realloc(det->results, cap * sizeof *r);
    if (!r)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_tag_detector_detect: %zu detections", n);
    det->results = r;
    det->results_cap = cap;
    return KT_OK;
}

/* The buffer the library may write to: the caller's unless it would blur it in place. */
static kt_status kt__input_buffer(kt_tag_detector *det, const kt_image *img, uint8_t **buf)
{
    if (!(det->td->quad_decimate > 1.0f) && det->td->quad_sigma != 0.0f) {
        size_t bytes = img->stride * (size_t)img->height;
        if (bytes > det->scratch_cap) {
            uint8_t *s = realloc(det->scratch, bytes);
            if (!s)
                return kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_tag_detector_detect: %zu-byte image copy", bytes);
            det->scratch = s;
            det->scratch_cap = bytes;
        }
        memcpy(det->scratch, img->buf, bytes);
        *buf = det->scratch;
    } else {
        *buf = img->buf; /* read only on this path (apriltag_detector_detect, step 1) */
    }
    return KT_OK;
}

/* AprilTag 3.3's threshold step works on 4x4 tiles of the (decimated) quad image and reads
 * out of bounds when a side has fewer than 4 pixels (seen as a SEGV in apriltag_quad_thresh on
 * 1x1 and 3x2 images). No tag fits such an image, so it has no detections. */
static int kt__quad_image_too_small(float decimate, const kt_image *img)
{
    double f = decimate > 1.0f ? (double)decimate : 1.0;
    return floor(img->width / f) < 4.0 || floor(img->height / f) < 4.0;
}

kt_status kt_tag_detector_detect(kt_tag_detector *det, const kt_image *img, kt_tag_detection **out,
                                 size_t *count)
{
    if (!det || !out || !count)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_tag_detector_detect: detector, out or count is NULL");
    kt_status s = kt_image_validate(img);
    if (s != KT_OK)
        return s;
    if (kt__quad_image_too_small(det->td->quad_decimate, img)) {
        *out = NULL;
        *count = 0;
        return KT_OK;
    }
    uint8_t *buf = NULL;
    s = kt__input_buffer(det, img, &buf);
    if (s != KT_OK)
        return s;
    image_u8_t im = {.width = img->width, .height = img->height, .stride = (int32_t)img->stride, .buf = buf};
    zarray_t *found = apriltag_detector_detect(det->td, &im);
    if (!found)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_tag_detector_detect: AprilTag returned no result list");
    size_t n = (size_t)zarray_size(found);
    s = kt__reserve(det, n);
    if (s != KT_OK) {
        apriltag_detections_destroy(found);
        return s;
    }
    for (size_t i = 0; i < n; ++i) {
        apriltag_detection_t *d;
        zarray_get(found, (int)i, &d);
        kt_tag_detection *r = &det->results[i];
        r->id = d->id;
        r->hamming = d->hamming;
        r->decision_margin = d->decision_margin;
        r->center[0] = d->c[0];
        r->center[1] = d->c[1];
        memcpy(r->corners, d->p, sizeof r->corners);
    }
    apriltag_detections_destroy(found);
    if (n > 1)
        qsort(det->results, n, sizeof det->results[0], kt__cmp_detection);
    *out = n ? det->results : NULL;
    *count = n;
    return KT_OK;
}

kt_status kt_tag_family_code_count(const char *family, size_t *out)
{
    const kt__tag_family_entry *e = family ? kt__find_family(family) : NULL;
    if (!e)
        return kt__unknown_family(family ? family : "(null)");
    apriltag_family_t *fam = e->create();
    if (!fam)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "tag family %s", e->name);
    *out = fam->ncodes;
    e->destroy(fam);
    return KT_OK;
}

kt_status kt_tag_pattern_get(const char *family, int id, kt_tag_pattern *out)
{
    const kt__tag_family_entry *e = family ? kt__find_family(family) : NULL;
    if (!e)
        return kt__unknown_family(family ? family : "(null)");
    apriltag_family_t *fam = e->create();
    if (!fam)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "tag family %s", e->name);
    kt_status s = KT_OK;
    if (id < 0 || (uint32_t)id >= fam->ncodes) {
        s = kt_fail(KT_ERR_INVALID_ARG, "tag family %s: id %d out of range, expected 0..%u", e->name, id,
                    (unsigned)fam->ncodes - 1u);
    } else if (fam->total_width <= 0 || fam->total_width > KT_TAG_PATTERN_MAX) {
        s = kt_fail(KT_ERR_UNSUPPORTED, "tag family %s: %d cells per side, at most %d supported", e->name,
                    fam->total_width, KT_TAG_PATTERN_MAX);
    } else {
        image_u8_t *im = apriltag_to_image(fam, id);
        if (!im) {
            s = kt_fail(KT_ERR_OUT_OF_MEMORY, "tag family %s: drawing id %d", e->name, id);
        } else {
            kt_tag_pattern p;
            memset(&p, 0, sizeof p);
            p.id = id;
            p.total_width = fam->total_width;
            p.width_at_border = fam->width_at_border;
            p.border_start = (fam->total_width - fam->width_at_border) / 2;
            p.reversed_border = fam->reversed_border;
            for (int r = 0; r < p.total_width; ++r)
                for (int c = 0; c < p.total_width; ++c)
                    p.cells[r * p.total_width + c] = im->buf[r * im->stride + c] ? 255 : 0;
            /* libapriltag does not export image_u8_destroy; its image_u8_create is two
             * callocs (the struct and the buffer). */
            free(im->buf);
            free(im);
            *out = p;
        }
    }
    e->destroy(fam);
    return s;
}
