/*
 * invanim render MOTION.bvh --camera C -o OUT.y4m [--textured] [--stick]
 *                [--frames A:B] [--step K] [--background VIDEO.y4m]
 *                [--shape SHAPE.txt] [--noise SIGMA] [--seed N]
 *
 * Render a BVH motion through a pinhole camera into a Y4M video: shaded
 * capsules (optionally textured, the tracker's test fixture) or a stick
 * figure, over a plain or a video background.  The core does the drawing
 * (ia_render_body) into a frame buffer and a depth buffer owned here.
 * --noise adds deterministic Gaussian sensor noise (the tracker's test
 * condition) to the gray levels of every output frame.
 */
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "ia_y4m.h"

static const char render_help[] =
    "usage: invanim render MOTION.bvh --camera C -o OUT.y4m [--textured] [--stick]\n"
    "                      [--frames A:B] [--step K] [--background VIDEO.y4m]\n"
    "                      [--shape SHAPE.txt] [--noise SIGMA] [--seed N]\n"
    "\n"
    "Render a BVH motion seen by a pinhole camera into a YUV4MPEG2 video (ffmpeg\n"
    "-i OUT.y4m OUT.mp4 makes an MP4 of it).  The body is a capsule per bone,\n"
    "Lambert-shaded under a fixed light, z-buffered; fixed-point core.\n"
    "\n"
    "  MOTION.bvh          the motion (every frame is rendered unless --frames)\n"
    "  --camera C          f,cx,cy,W,H:ex,ey,ez:tx,ty,tz  focal length and principal\n"
    "                      point in pixels, image size; eye and target in the BVH's\n"
    "                      world coordinates, up +Y; image x right, y down;\n"
    "                      auto[:SHOT]: the still camera invanim camera gives for\n"
    "                      the motion over --frames (320x240, SHOT long by\n"
    "                      default), printed on stderr\n"
    "  -o OUT.y4m          output; written to a temporary file renamed into place\n"
    "                      when complete (nothing is left on error); - for stdout\n"
    "  --textured          a deterministic texture fixed to every part (moves\n"
    "                      rigidly with it, so optical flow can follow it)\n"
    "  --stick             a stick figure (white lines and joint dots with a black\n"
    "                      outline) instead of capsules\n"
    "  --frames A:B        frames A up to B-1 (0-based, B exclusive, as a Python\n"
    "                      slice; A: or :B leave an end open; default all)\n"
    "  --step K            every K-th frame of that range (default 1); the output's\n"
    "                      frame rate is the BVH's divided by K\n"
    "  --background V.y4m  draw over the frames of a Y4M video of the camera's size\n"
    "                      (mono or 4:2:0); BVH frame f is drawn over video frame f\n"
    "                      (so --frames 80:81 shows video frame 80), the video\n"
    "                      looping from its start when it is shorter.  The\n"
    "                      output is then 4:2:0 with the video's colour, neutral\n"
    "                      where the body is drawn.  Default: a plain gray (64)\n"
    "                      background and monochrome output\n"
    "  --shape SHAPE.txt   per-joint capsule radii overriding the default (0.2 of\n"
    "                      the bone length within [0.03, 0.055] of the body's\n"
    "                      height H, 0.085 H for the trunk, 0.055 H for the head):\n"
    "                      lines `JOINT_NAME RADIUS` (the bone from the joint's\n"
    "                      parent to it; an End Site is PARENT_end) in the BVH's\n"
    "                      units, `#` comments, RADIUS 0 removes a capsule\n"
    "  --noise SIGMA       add zero-mean Gaussian sensor noise of standard deviation\n"
    "                      SIGMA gray levels (0..64, default 0: none) to every pixel\n"
    "                      of the gray (luma) plane of every output frame, body and\n"
    "                      background alike, rounded and clamped to 0..255.  The\n"
    "                      noise is deterministic: a sum of 12 uniform variates\n"
    "                      (exactly zero mean, unit variance, bounded at 6 sigma)\n"
    "                      from an xorshift64* generator seeded by --seed, one\n"
    "                      stream over the output frames in order, so the same\n"
    "                      command always writes the same video on every platform\n"
    "  --seed N            the noise generator's seed, 0..2147483647 (default 1)\n"
    "\n"
    "A camera that sees no part of the body in any rendered frame is an error.\n"
    "\n"
    "Exit status: 0 ok, 1 bad input (messages name FILE:LINE; no output file is\n"
    "left) or a camera that does not see the body, 2 bad usage.\n";

/* fps = 1e9 / frame_ns / step as a small ratio: an integer rate when the
 * frame time is one to 0.1%, else the exact ratio. */
static void frame_rate(int64_t frame_ns, int step, int *num, int *den)
{
    double fps = frame_ns > 0 ? 1e9 / (double)frame_ns / step : 25.0;
    double r = (double)(long)(fps + 0.5);
    if (r >= 1 && (fps - r < 0.001 * r && r - fps < 0.001 * r)) {
        *num = (int)r;
        *den = 1;
    } else {
        *num = (int)(fps * 1000 + 0.5);
        *den = 1000;
        if (*num < 1) *num = 1;
    }
}

/* Sensor noise: xorshift64* (seeded through splitmix64, so every seed,
 * 0 included, gives a full-period stream) and a sum of 12 uniform 16-bit
 * variates: 12 * (2^32 - 1) / 12 = 2^32 - 1 variance, so (sum - mean) /
 * 65536 has mean 0 and variance 1 - 2^-32; bounded at +-6.  Integer
 * draws and one double multiply-add per pixel: bit-identical everywhere. */
typedef struct noise_rng {
    uint64_t s;
} noise_rng;

static void noise_seed(noise_rng *r, uint64_t seed)
{
    uint64_t z = seed + 0x9E3779B97F4A7C15u;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9u;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBu;
    z ^= z >> 31;
    r->s = z ? z : 0x2545F4914F6CDD1Du;
}

static uint64_t noise_next(noise_rng *r)
{
    r->s ^= r->s >> 12;
    r->s ^= r->s << 25;
    r->s ^= r->s >> 27;
    return r->s * 0x2545F4914F6CDD1Du;
}

/* One standard normal variate (approximately: Irwin-Hall of 12). */
static double noise_gauss(noise_rng *r)
{
    int64_t sum = 0;
    int k;
    for (k = 0; k < 3; k++) {
        uint64_t u = noise_next(r);
        sum += (int64_t)(u & 0xFFFF) + (int64_t)((u >> 16) & 0xFFFF) +
               (int64_t)((u >> 32) & 0xFFFF) + (int64_t)(u >> 48);
    }
    return (double)(sum - 393210) / 65536.0; /* 12 * 65535 / 2 */
}

static void add_noise(noise_rng *r, double sigma, uint8_t *luma, size_t npix)
{
    size_t p;
    for (p = 0; p < npix; p++) {
        double v = (double)luma[p] + sigma * noise_gauss(r);
        long q = (long)(v >= 0 ? v + 0.5 : v - 0.5);
        luma[p] = (uint8_t)(q < 0 ? 0 : q > 255 ? 255 : q);
    }
}

int ia_cmd_render(int argc, char **argv)
{
    static ia_skeleton s;
    static ia_pose pose;
    static ia_xform world[INVANIM_MAX_JOINTS];
    static ia_body_shape shape;
    const char *path = NULL, *cam_arg = NULL, *out = NULL, *bg_path = NULL, *shape_path = NULL;
    const char *frames_arg = NULL, *v;
    unsigned flags = 0;
    int i, step = 1, a, b, motion_line, fnum, fden, frame, rc = 1, bg_open = 0, seed = 1, seen = 0, nout = 0;
    long bg_count = 0; /* the background's frames, once read to its end */
    double noise = 0;
    noise_rng rng;
    char *text = NULL, err[IA_ERRMSG];
    size_t len, motion_at, npix;
    ia_camera cam;
    ia_fix *values = NULL;
    uint8_t *luma = NULL, *bgl = NULL, *chroma = NULL;
    int32_t *zbuf = NULL;
    ia_bvh_reader rd;
    ia_bvh_error berr;
    ia_y4m_reader bg;
    ia_y4m_writer wr;
    ia_status st;
    ia_image im;

    memset(&wr, 0, sizeof wr);
    memset(&bg, 0, sizeof bg);
    if (cli_wants_help(argc, argv)) {
        fputs(render_help, stdout);
        return 0;
    }
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--camera")) {
            if (!(cam_arg = cli_value("render", argc, argv, &i))) return 2;
        } else if (!strcmp(argv[i], "-o")) {
            if (!(out = cli_value("render", argc, argv, &i))) return 2;
        } else if (!strcmp(argv[i], "--textured")) {
            flags |= IA_RENDER_TEXTURED;
        } else if (!strcmp(argv[i], "--stick")) {
            flags |= IA_RENDER_STICK;
        } else if (!strcmp(argv[i], "--frames")) {
            if (!(frames_arg = cli_value("render", argc, argv, &i))) return 2;
        } else if (!strcmp(argv[i], "--step")) {
            if (!(v = cli_value("render", argc, argv, &i))) return 2;
            if (!cli_int("render", "--step", v, 1, 1000000, &step)) return 2;
        } else if (!strcmp(argv[i], "--background")) {
            if (!(bg_path = cli_value("render", argc, argv, &i))) return 2;
        } else if (!strcmp(argv[i], "--shape")) {
            if (!(shape_path = cli_value("render", argc, argv, &i))) return 2;
        } else if (!strcmp(argv[i], "--noise")) {
            if (!(v = cli_value("render", argc, argv, &i))) return 2;
            if (!cli_double("render", "--noise", v, 0, 64, &noise)) return 2;
        } else if (!strcmp(argv[i], "--seed")) {
            if (!(v = cli_value("render", argc, argv, &i))) return 2;
            if (!cli_int("render", "--seed", v, 0, 2147483647L, &seed)) return 2;
        } else if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "invanim render: unknown option '%s' (see invanim render --help)\n",
                    argv[i]);
            return 2;
        } else if (!path) {
            path = argv[i];
        } else {
            fprintf(stderr, "invanim render: one BVH file only (see invanim render --help)\n");
            return 2;
        }
    }
    if (!path || !cam_arg || !out) {
        fprintf(stderr, "invanim render: %s needed (see invanim render --help)\n",
                !path ? "a BVH file is" : !cam_arg ? "--camera is" : "-o OUT.y4m is");
        return 2;
    }
    {
        int k = cli_camera_for("render", cam_arg, path, frames_arg, &cam);
        if (k <= 0) return k ? 1 : 2;
    }
    {
        const char *ins[3];
        ins[0] = path; ins[1] = bg_path; ins[2] = shape_path;
        if (!cli_outputs_distinct("render", &out, 1, ins, 3)) return 2;
    }
    if (!cli_read_bvh("render", path, &s, &text, &len, &motion_at, &motion_line)) return 1;
    if (s.nframes <= 0) {
        fprintf(stderr, "invanim render: %s: no frames\n", path);
        goto done;
    }
    a = 0;
    b = s.nframes;
    if (frames_arg && !cli_parse_range("render", "--frames", frames_arg, s.nframes, &a, &b)) { rc = 2; goto done; }
    ia_body_shape_default(&s, &shape);
    if (shape_path) {
        size_t sl;
        int line;
        char *st_text = cli_read_text("render", shape_path, &sl);
        if (!st_text) goto done;
        st = ia_body_shape_parse(&s, st_text, sl, &shape, &line);
        free(st_text);
        if (st != IA_OK) {
            fprintf(stderr, "invanim render: %s:%d: unknown joint or bad radius\n", shape_path, line);
            goto done;
        }
    }
    npix = (size_t)cam.width * (size_t)cam.height;
    values = (ia_fix *)calloc((size_t)s.nchannels + 1, sizeof *values);
    luma = (uint8_t *)malloc(npix);
    bgl = (uint8_t *)malloc(npix);
    chroma = (uint8_t *)malloc(2 * (size_t)IA_Y4M_CHROMA_SIDE(cam.width) *
                               (size_t)IA_Y4M_CHROMA_SIDE(cam.height));
    zbuf = (int32_t *)malloc(IA_ZBUF_BYTES(cam.width, cam.height));
    if (!values || !luma || !bgl || !chroma || !zbuf) {
        fprintf(stderr, "invanim render: out of memory\n");
        goto done;
    }
    if (bg_path) {
        if (ia_y4m_open(&bg, bg_path, err, sizeof err) != IA_OK) {
            fprintf(stderr, "invanim render: %s\n", err);
            goto done;
        }
        bg_open = 1;
        if (bg.width != cam.width || bg.height != cam.height) {
            fprintf(stderr, "invanim render: %s: the video is %dx%d, the camera %dx%d\n", bg_path,
                    bg.width, bg.height, cam.width, cam.height);
            goto done;
        }
    }
    frame_rate(s.frame_ns, step, &fnum, &fden);
    if (ia_y4m_create(&wr, out, cam.width, cam.height, bg_path ? IA_Y4M_420 : IA_Y4M_MONO, fnum,
                      fden, err, sizeof err) != IA_OK) {
        fprintf(stderr, "invanim render: %s\n", err);
        goto done;
    }
    im.data = luma;
    im.width = cam.width;
    im.height = cam.height;
    im.stride = cam.width;
    noise_seed(&rng, (uint64_t)seed);
    ia_bvh_reader_init(&rd, text, len, motion_at, motion_line);
    for (frame = 0; frame < b; frame++) {
        st = ia_bvh_next_frame(&rd, &s, values, &berr);
        if (st != IA_OK) {
            fprintf(stderr, "invanim render: %s:%d: %s\n", path, berr.line,
                    st == IA_ERR_EOF ? "fewer frames than declared" : berr.msg);
            goto done;
        }
        if (frame < a || (frame - a) % step) continue;
        if (bg_path) {
            /* BVH frame `frame` over video frame `frame` (modulo the
             * video's length once it is known): read on, or from the start
             * again, to it */
            long want = bg_count > 0 ? frame % bg_count : frame;
            for (;;) {
                if (bg.frame > want) { /* behind us: from the start */
                    ia_y4m_close(&bg);
                    bg_open = 0;
                    if (ia_y4m_open(&bg, bg_path, err, sizeof err) != IA_OK) {
                        fprintf(stderr, "invanim render: %s\n", err);
                        goto done;
                    }
                    bg_open = 1;
                }
                st = ia_y4m_read_frame(&bg, bgl, cam.width, chroma, err, sizeof err);
                if (st == IA_ERR_EOF && bg.frame > 0 && bg_count == 0) { /* its length: now known */
                    bg_count = bg.frame;
                    want = frame % bg_count;
                    bg.frame = want + 1; /* force the reopen above */
                    continue;
                }
                if (st != IA_OK) {
                    fprintf(stderr, "invanim render: %s\n", st == IA_ERR_EOF ? "background: no frames" : err);
                    goto done;
                }
                if (bg.frame - 1 == want) break;
            }
            memcpy(luma, bgl, npix);
            memset(zbuf, 0, IA_ZBUF_BYTES(cam.width, cam.height));
        } else {
            ia_render_clear(&im, 64, zbuf);
        }
        ia_pose_from_channels(&s, values, &pose);
        ia_fk(&s, &pose, world);
        st = ia_render_body(&s, &shape, world, &cam, flags, &im, zbuf);
        if (st != IA_OK) {
            fprintf(stderr, "invanim render: frame %d: %s\n", frame, ia_strerror(st));
            goto done;
        }
        nout++;
        if (!seen) { /* anything drawn: depth written, or a pixel changed */
            size_t p;
            for (p = 0; p < npix && !seen; p++)
                seen = zbuf[p] != 0 || luma[p] != (bg_path ? bgl[p] : 64);
        }
        if (bg_path) {
            /* Neutral colour under the body: a chroma sample whose 2x2
             * luma block was drawn on. */
            int cw = IA_Y4M_CHROMA_SIDE(cam.width), ch = IA_Y4M_CHROMA_SIDE(cam.height), x, y;
            for (y = 0; y < cam.height; y++)
                for (x = 0; x < cam.width; x++) {
                    size_t p = (size_t)y * (size_t)cam.width + (size_t)x;
                    if (luma[p] != bgl[p] || zbuf[p]) {
                        size_t c = (size_t)(y / 2) * (size_t)cw + (size_t)(x / 2);
                        chroma[c] = 128;
                        chroma[c + (size_t)cw * (size_t)ch] = 128;
                    }
                }
        }
        if (noise > 0) add_noise(&rng, noise, luma, npix);
        if (ia_y4m_write_frame(&wr, luma, cam.width, bg_path ? chroma : NULL, err, sizeof err) !=
            IA_OK) {
            fprintf(stderr, "invanim render: %s\n", err);
            goto done;
        }
    }
    if (!seen) {
        fprintf(stderr, "invanim render: --camera: the camera sees no part of the body in any of the %d "
                        "frame%s rendered (%d..%d of %s): behind it or outside its %dx%d image; "
                        "nothing written\n", nout, nout == 1 ? "" : "s", a, b - 1, path, cam.width, cam.height);
        goto done;
    }
    if (ia_y4m_commit(&wr, err, sizeof err) != IA_OK) {
        fprintf(stderr, "invanim render: %s\n", err);
        goto done;
    }
    rc = 0;
done:
    if (rc) ia_y4m_abort(&wr);
    if (bg_open) ia_y4m_close(&bg);
    free(values);
    free(luma);
    free(bgl);
    free(chroma);
    free(zbuf);
    free(text);
    return rc;
}
