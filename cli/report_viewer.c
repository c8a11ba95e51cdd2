/* cli/report_viewer.c: the report's 3D viewer. The exported .glb plays next to the source
 * skeleton (lines and spheres at joint positions from FK, one set per source frame), with
 * play/pause and a time slider, rendered by three.js (npm `three`, pinned by
 * cli/report_assets/package-lock.json).
 *
 * The page must work offline, so three.js is copied in: each ES module is a base64 data: URL
 * in an import map (WHATWG HTML, "import maps"), keyed by a bare specifier. A module loaded
 * from a data: URL has no base to resolve relative imports against, so the relative
 * specifiers of the files used ('./three.core.js', '../utils/...') are rewritten to bare
 * specifiers the map also holds; any relative import left afterwards means an unknown
 * three.js layout and fails the write rather than the page. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli/report_internal.h"
#include "core/atomic_file.h"
#include "solver/fk.h"

#ifndef KT_REPORT_ASSETS_DIR
#define KT_REPORT_ASSETS_DIR "cli/report_assets/node_modules"
#endif

const char *kt_report_assets_dir(void)
{
    const char *env = getenv("KINETAG_ASSETS");
    return env && *env ? env : KT_REPORT_ASSETS_DIR;
}

int kt__report_has_viewer(const kt_report *r) { return r->glb_path != NULL || r->source.motion != NULL; }

/* One module of the import map: where it is under the assets folder, the specifier it is
 * mapped to, and the relative imports in it rewritten to mapped specifiers. */
typedef struct kt__module {
    const char *file, *specifier;
    const char *from[2], *to[2];
} kt__module;

static const kt__module kt__modules[] = {
    {"three/build/three.core.js", "three/core", {NULL, NULL}, {NULL, NULL}},
    {"three/build/three.module.js", "three", {"'./three.core.js'", NULL}, {"'three/core'", NULL}},
    {"three/examples/jsm/utils/BufferGeometryUtils.js", "three/addons/utils/BufferGeometryUtils.js", {NULL, NULL},
     {NULL, NULL}},
    {"three/examples/jsm/utils/SkeletonUtils.js", "three/addons/utils/SkeletonUtils.js", {NULL, NULL}, {NULL, NULL}},
    {"three/examples/jsm/loaders/GLTFLoader.js",
     "three/addons/loaders/GLTFLoader.js",
     {"'../utils/BufferGeometryUtils.js'", "'../utils/SkeletonUtils.js'"},
     {"'three/addons/utils/BufferGeometryUtils.js'", "'three/addons/utils/SkeletonUtils.js'"}},
};
#define KT__MODULE_COUNT (sizeof kt__modules / sizeof kt__modules[0])

/* s with every `from` replaced by `to` (malloc'd; *n in/out is the length). */
static char *kt__replace(char *s, size_t *n, const char *from, const char *to)
{
    const size_t lf = strlen(from), lt = strlen(to);
    size_t hits = 0;
    for (const char *p = strstr(s, from); p; p = strstr(p + lf, from))
        ++hits;
    char *out = malloc(*n + hits * (lt > lf ? lt - lf : 0) + 1);
    if (!out)
        return NULL;
    char *o = out;
    const char *p = s;
    for (const char *q = strstr(p, from); q; q = strstr(p, from)) {
        memcpy(o, p, (size_t)(q - p));
        o += q - p;
        memcpy(o, to, lt);
        o += lt;
        p = q + lf;
    }
    const size_t rest = strlen(p);
    memcpy(o, p, rest + 1);
    *n = (size_t)(o - out) + rest;
    return out;
}

/* Reads one module and rewrites its relative imports. */
static kt_status kt__module_load(const char *dir, const kt__module *m, char **out, size_t *size)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", dir, m->file);
    char *text = NULL;
    size_t n = 0;
    if (kt_file_read_all(path, &text, &n) != KT_OK)
        return kt_fail(KT_ERR_NOT_FOUND,
                       "report: three.js is missing: %s cannot be read (assets folder %s, from %s); run "
                       "scripts/setup.sh (npm ci in cli/report_assets) or set KINETAG_ASSETS to a node_modules "
                       "folder holding three",
                       path, dir, getenv("KINETAG_ASSETS") && *getenv("KINETAG_ASSETS") ? "KINETAG_ASSETS" : "the build");
    for (int i = 0; i < 2 && m->from[i]; ++i) {
        char *t = kt__replace(text, &n, m->from[i], m->to[i]);
        free(text);
        if (!t)
            return kt_fail(KT_ERR_OUT_OF_MEMORY, "report: rewriting %s", path);
        text = t;
    }
    /* A relative import still there would not resolve from a data: URL. */
    static const char *const relative[] = {"from './", "from '../", "from \"./", "from \"../", "import('./",
                                           "import('../"};
    for (size_t i = 0; i < sizeof relative / sizeof relative[0]; ++i)
        if (strstr(text, relative[i])) {
            free(text);
            return kt_fail(KT_ERR_UNSUPPORTED,
                           "report: %s has a relative import (%s...) this three.js layout was not expected to "
                           "have; use the version pinned in cli/report_assets/package-lock.json",
                           path, relative[i]);
        }
    *out = text;
    *size = n;
    return KT_OK;
}

/* The version string of the three package ("0.187.0"), or "unknown". */
static void kt__three_version(const char *dir, char *out, size_t cap)
{
    char path[4096], *json = NULL;
    size_t n = 0;
    snprintf(out, cap, "unknown");
    snprintf(path, sizeof path, "%s/three/package.json", dir);
    if (kt_file_read_all(path, &json, &n) != KT_OK)
        return;
    const char *v = strstr(json, "\"version\"");
    if (v && (v = strchr(v + 9, '"')) != NULL) {
        const char *e = strchr(v + 1, '"');
        if (e && (size_t)(e - v - 1) < cap)
            snprintf(out, cap, "%.*s", (int)(e - v - 1), v + 1);
    }
    free(json);
}

/* The source skeleton as JSON: parents, names, frame rate and world joint positions per
 * frame (mm resolution, which is all a viewer can show). */
static kt_status kt__skeleton_json(FILE *f, const kt_motion *m)
{
    const kt_skeleton *sk = m->skel;
    kt_xform *world = malloc(sk->joint_count * sizeof *world);
    if (!world)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "report: %zu joint frames", sk->joint_count);
    fprintf(f, "{\"fps\":%.9g,\"frames\":%zu,\"joints\":%zu,\"parents\":[", m->frame_rate, m->frame_count,
            sk->joint_count);
    for (size_t j = 0; j < sk->joint_count; ++j)
        fprintf(f, "%s%d", j ? "," : "", sk->joints[j].parent);
    fputs("],\"names\":[", f);
    for (size_t j = 0; j < sk->joint_count; ++j) {
        if (j)
            fputc(',', f);
        kt__json_string_write(f, sk->joints[j].name);
    }
    fputs("],\"positions\":[", f);
    for (size_t k = 0; k < m->frame_count; ++k) {
        kt_fk_run(sk, kt_motion_pose_const(m, k), world);
        for (size_t j = 0; j < sk->joint_count; ++j) {
            const kt_vec3 p = world[j].t;
            fprintf(f, "%s%.3f,%.3f,%.3f", k || j ? "," : "", isfinite(p.x) ? p.x : 0.0, isfinite(p.y) ? p.y : 0.0,
                    isfinite(p.z) ? p.z : 0.0);
        }
    }
    fputs("]}", f);
    free(world);
    return KT_OK;
}

/* The page script. It sets the status text (cli/report.h) once the clip is loaded and three
 * frames have been rendered, or an error. Written without "http" anywhere so a grep for
 * network addresses finds none in the page. */
static const char *const kt__viewer_js[] = {
    "import * as THREE from 'three';\n",
    "import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';\n",
    "const setStatus = (s) => { document.title = s; document.getElementById('viewer-status').textContent = s; };\n",
    "const fail = (e) => setStatus('kinetag-report: viewer error: ' + (e && e.message ? e.message : e));\n",
    "try {\n",
    "  const data = JSON.parse(document.getElementById('viewer-data').textContent);\n",
    "  const host = document.getElementById('viewer');\n",
    "  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });\n",
    "  renderer.setPixelRatio(window.devicePixelRatio || 1);\n",
    "  renderer.setSize(host.clientWidth, host.clientHeight);\n",
    "  host.appendChild(renderer.domElement);\n",
    "  const scene = new THREE.Scene();\n",
    "  scene.background = new THREE.Color(0xf4f6fa);\n",
    "  scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 2.0));\n",
    "  const sun = new THREE.DirectionalLight(0xffffff, 2.0); sun.position.set(3, 6, 4); scene.add(sun);\n",
    "  const grid = new THREE.GridHelper(20, 40, 0x8899aa, 0xc8d0da); scene.add(grid);\n",
    "  const camera = new THREE.PerspectiveCamera(35, host.clientWidth / host.clientHeight, 0.05, 200);\n",
    "  const box = new THREE.Box3();\n",
    "  let skel = null;\n",
    "  const src = data.source;\n",
    "  const off = new THREE.Vector3(data.offset[0], data.offset[1], data.offset[2]);\n",
    "  if (src) {\n",
    "    const bones = [];\n",
    "    for (let j = 0; j < src.joints; ++j) if (src.parents[j] >= 0) bones.push(j);\n",
    "    const lineGeo = new THREE.BufferGeometry();\n",
    "    lineGeo.setAttribute('position', new THREE.BufferAttribute(new Float32Array(bones.length * 6), 3));\n",
    "    const lines = new THREE.LineSegments(lineGeo, new THREE.LineBasicMaterial({ color: 0x1f77b4 }));\n",
    "    lines.frustumCulled = false;\n",
    "    const balls = new THREE.InstancedMesh(new THREE.SphereGeometry(0.03, 12, 8),\n",
    "      new THREE.MeshStandardMaterial({ color: 0x1f77b4, roughness: 0.6 }), src.joints);\n",
    "    balls.frustumCulled = false;\n",
    "    scene.add(lines); scene.add(balls);\n",
    "    skel = { bones, lines, balls };\n",
    "    for (let i = 0; i < src.positions.length; i += 3)\n",
    "      box.expandByPoint(new THREE.Vector3(src.positions[i], src.positions[i + 1], src.positions[i + 2]).add(off));\n",
    "  }\n",
    "  const joint = new THREE.Vector3(), other = new THREE.Vector3(), m4 = new THREE.Matrix4();\n",
    "  const jointAt = (t, j, out) => {\n",
    "    const f = Math.min(Math.max(t * src.fps, 0), src.frames - 1), k = Math.floor(f), a = f - k;\n",
    "    const k1 = Math.min(k + 1, src.frames - 1), p = src.positions, i0 = (k * src.joints + j) * 3, i1 = (k1 * src.joints + j) * 3;\n",
    "    return out.set(p[i0] + a * (p[i1] - p[i0]), p[i0 + 1] + a * (p[i1 + 1] - p[i0 + 1]), p[i0 + 2] + a * (p[i1 + 2] - p[i0 + 2])).add(off);\n",
    "  };\n",
    "  const drawSkeleton = (t) => {\n",
    "    if (!skel) return;\n",
    "    const pos = skel.lines.geometry.attributes.position;\n",
    "    skel.bones.forEach((j, b) => {\n",
    "      jointAt(t, j, joint); jointAt(t, src.parents[j], other);\n",
    "      pos.setXYZ(2 * b, joint.x, joint.y, joint.z); pos.setXYZ(2 * b + 1, other.x, other.y, other.z);\n",
    "    });\n",
    "    pos.needsUpdate = true;\n",
    "    for (let j = 0; j < src.joints; ++j) skel.balls.setMatrixAt(j, m4.makeTranslation(jointAt(t, j, joint)));\n",
    "    skel.balls.instanceMatrix.needsUpdate = true;\n",
    "  };\n",
    "  let mixer = null, duration = src ? (src.frames - 1) / src.fps : 0, clipName = data.clip || (src ? data.sourceName : '');\n",
    "  const fps = data.fps > 0 ? data.fps : (src ? src.fps : 30);\n",
    "  const slider = document.getElementById('viewer-time'), label = document.getElementById('viewer-frame');\n",
    "  const play = document.getElementById('viewer-play');\n",
    "  let playing = true, t = 0, last = null, drawn = 0, frames = 0, ready = false;\n",
    "  play.addEventListener('click', () => { playing = !playing; play.textContent = playing ? 'Pause' : 'Play'; last = null; });\n",
    "  slider.addEventListener('input', () => { t = Number(slider.value) / fps; playing = false; play.textContent = 'Play'; });\n",
    "  const frame = (now) => { try { step(now); } catch (e) { ready = false; fail(e); } };\n",
    "  const step = (now) => {\n",
    "    if (!ready) return;\n",
    "    if (playing && last !== null && duration > 0) t = (t + (now - last) / 1000) % duration;\n",
    "    last = now;\n",
    "    if (mixer) mixer.setTime(t);\n",
    "    drawSkeleton(t);\n",
    "    renderer.render(scene, camera);\n",
    "    const k = Math.round(t * fps);\n",
    "    if (playing) slider.value = String(k);\n",
    "    label.textContent = 'frame ' + k + ' / ' + (frames - 1) + '  (' + t.toFixed(2) + ' s)';\n",
    "    if (++drawn === 3) {\n",
    "      const rc = renderer.domElement.getBoundingClientRect(), el = document.getElementById('viewer-status');\n",
    "      el.dataset.canvas = [rc.left + window.scrollX, rc.top + window.scrollY, rc.width, rc.height].map(Math.round).join(',');\n",
    "      setStatus('kinetag-report: viewer ready: ' + clipName + ', ' + frames + ' frames');\n",
    "    }\n",
    "    requestAnimationFrame(frame);\n",
    "  };\n",
    "  const start = () => {\n",
    "    frames = src ? src.frames : Math.round(duration * fps) + 1;\n",
    "    slider.max = String(frames - 1);\n",
    "    if (box.isEmpty()) box.set(new THREE.Vector3(-1, 0, -1), new THREE.Vector3(1, 2, 1));\n",
    "    const c = box.getCenter(new THREE.Vector3()), s = box.getSize(new THREE.Vector3());\n",
    "    const r = Math.max(s.x, s.y, s.z, 1.5);\n",
    "    camera.position.set(c.x + 0.7 * r, c.y + 0.35 * r, c.z + 1.5 * r);\n",
    "    camera.lookAt(c);\n",
    "    grid.position.set(Math.round(c.x), 0, Math.round(c.z));\n",
    "    ready = true;\n",
    "    requestAnimationFrame(frame);\n",
    "  };\n",
    "  const glb = document.getElementById('viewer-glb');\n",
    "  if (glb) {\n",
    "    const bin = atob(glb.textContent.trim()), bytes = new Uint8Array(bin.length);\n",
    "    for (let i = 0; i < bin.length; ++i) bytes[i] = bin.charCodeAt(i);\n",
    "    new GLTFLoader().parse(bytes.buffer, '', (gltf) => {\n",
    "      try {\n",
    "        const model = gltf.scene;\n",
    "        model.traverse((o) => { if (o.isMesh) o.frustumCulled = false; });\n",
    "        scene.add(model);\n",
    "        const clips = gltf.animations || [];\n",
    "        let clip = null;\n",
    "        if (data.clip) {\n",
    "          clip = clips.find((a) => a.name === data.clip);\n",
    "          if (!clip) throw new Error('the glb has no animation \\'' + data.clip + '\\' (it has: ' + clips.map((a) => a.name).join(', ') + ')');\n",
    "        } else if (clips.length) clip = clips[0];\n",
    "        if (clip) {\n",
    "          mixer = new THREE.AnimationMixer(model);\n",
    "          mixer.clipAction(clip).play();\n",
    "          clipName = clip.name;\n",
    "          duration = Math.max(duration, clip.duration);\n",
    "        } else if (!src) clipName = 'static';\n",
    "        for (let k = 0; k <= 8; ++k) {\n",
    "          if (mixer) mixer.setTime(duration * k / 8);\n",
    "          model.updateMatrixWorld(true);\n",
    "          box.expandByObject(model, true);\n",
    "        }\n",
    "        start();\n",
    "      } catch (e) { fail(e); }\n",
    "    }, fail);\n",
    "  } else start();\n",
    "} catch (e) { fail(e); }\n",
    NULL,
};

kt_status kt__report_viewer(FILE *f, const kt_report *r)
{
    const char *dir = kt_report_assets_dir();
    char *mod[KT__MODULE_COUNT] = {0};
    size_t mod_size[KT__MODULE_COUNT] = {0};
    char *glb = NULL;
    size_t glb_size = 0;
    kt_status st = KT_OK;
    for (size_t i = 0; i < KT__MODULE_COUNT && st == KT_OK; ++i)
        st = kt__module_load(dir, &kt__modules[i], &mod[i], &mod_size[i]);
    if (st == KT_OK && r->glb_path && kt_file_read_all(r->glb_path, &glb, &glb_size) != KT_OK) {
        char why[KT_STATUS_DETAIL_MAX];
        snprintf(why, sizeof why, "%s", kt_status_detail());
        st = kt_fail(KT_ERR_IO, "report: the glb cannot be read: %s", why);
    }
    if (st == KT_OK) {
        char version[32];
        kt__three_version(dir, version, sizeof version);
        const kt_motion *src = r->source.motion;
        const size_t frames = src ? src->frame_count : 0;
        fputs("<section class=\"card\" id=\"viewer-section\"><h2>3D viewer</h2>\n<p class=\"note\">", f);
        if (r->glb_path) {
            fputs("The exported character (", f);
            kt__html_write(f, r->glb_path);
            fputs(src ? ") beside the source skeleton (blue, drawn 1 m to the character's right)." : ").", f);
        } else {
            fputs("The source skeleton.", f);
        }
        fprintf(f, " Rendered with three.js %s (MIT licence), embedded.</p>\n", version);
        fprintf(f, "<div id=\"viewer\"></div>\n<div class=\"controls\"><button id=\"viewer-play\">Pause</button>"
                   "<input type=\"range\" id=\"viewer-time\" min=\"0\" max=\"%zu\" step=\"1\" value=\"0\">"
                   "<span id=\"viewer-frame\"></span></div>\n"
                   "<p id=\"viewer-status\">kinetag-report: viewer loading</p>\n</section>\n",
                frames ? frames - 1 : 0);
        fputs("<script type=\"application/json\" id=\"viewer-data\">{\"clip\":", f);
        kt__json_string_write(f, r->clip_name);
        fputs(",\"sourceName\":", f);
        kt__json_string_write(f, r->source.name ? r->source.name : "source");
        fprintf(f, ",\"fps\":%.9g,\"offset\":[%s,0,0],\"source\":", kt__report_fps(r), r->glb_path ? "-1" : "0");
        if (src)
            st = kt__skeleton_json(f, src);
        else
            fputs("null", f);
        fputs("}</script>\n", f);
    }
    if (st == KT_OK) {
        if (glb) {
            fputs("<script type=\"application/octet-stream\" id=\"viewer-glb\">", f);
            kt__base64_write(f, glb, glb_size);
            fputs("</script>\n", f);
        }
        fputs("<script type=\"importmap\">{\"imports\":{", f);
        for (size_t i = 0; i < KT__MODULE_COUNT; ++i) {
            fprintf(f, "%s\"%s\":\"data:text/javascript;base64,", i ? "," : "", kt__modules[i].specifier);
            kt__base64_write(f, mod[i], mod_size[i]);
            fputc('"', f);
        }
        fputs("}}</script>\n", f);
        /* A module graph that fails to load never runs the script; onerror reports it. */
        fputs("<script type=\"module\" onerror=\"document.title='kinetag-report: viewer error: three.js failed to "
              "load';document.getElementById('viewer-status').textContent=document.title\">\n",
              f);
        for (size_t i = 0; kt__viewer_js[i]; ++i)
            fputs(kt__viewer_js[i], f);
        fputs("</script>\n", f);
    }
    for (size_t i = 0; i < KT__MODULE_COUNT; ++i)
        free(mod[i]);
    free(glb);
    return st;
}
