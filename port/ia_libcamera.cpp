/*
 * port/ia_libcamera.cpp - ia_libcamera.h over libcamera (C++17 inside, the C
 * API outside; every entry point catches all exceptions).
 *
 * Built by the Makefile only when pkg-config finds libcamera and c++ exists,
 * with -DIA_HAVE_LIBCAMERA (which turns port/ia_libcamera_stub.c off).
 *
 * Versions: what this file touches differs between libcamera 0.0.x (Debian
 * 12 has 0.0.3) and 0.1 and later in these places only:
 *   - Camera::generateConfiguration took `const StreamRoles &` (a
 *     std::vector) up to 0.0.x and takes a `Span<const StreamRole>` from
 *     0.1, later joined by a std::initializer_list overload (and libcamera's
 *     main-branch headers move to std::span).  A `const std::vector<
 *     StreamRole>` lvalue binds to every one of these (and not to the
 *     initializer_list overload), so viewfinder_config() needs no #if;
 *     tests/test_libcamera_queue.cpp compiles the call against mocks of
 *     the three signatures over the installed libcamera::Span.
 *   - FrameBuffer::planes() returns a const std::vector & (0.0.3) and a
 *     std::span in main-branch headers: only empty() and [0] are used.
 *   - FrameMetadata gained FrameStartup: anything but FrameSuccess is
 *     skipped.
 *   - CameraConfiguration::transform (0.0.x, 0.1) became orientation
 *     (0.2): left at its default here, so neither is named.
 *   - Headers that use std::span need C++20: the Makefile compiles this file
 *     as C++17 and falls back to C++20 when libcamera's headers do not
 *     compile as C++17.
 * <libcamera/version.h> with LIBCAMERA_VERSION_MAJOR / MINOR / PATCH exists
 * in all of them (checked below; IA_LC_VERSION is the number, for what
 * comes next).  Unchanged across them: CameraManager start/stop/cameras,
 * acquire/release, validate/configure, StreamConfiguration stride and
 * formats(), FrameBufferAllocator, createRequest/addBuffer/queueRequest,
 * Request::reuse(ReuseBuffers), SharedFD::get, Signal connect/disconnect.
 */
#include "ia_libcamera.h"
#include "ia_libcamera_impl.hpp"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

#include <map>
#include <memory>
#include <mutex>
#include <new>
#include <string>
#include <vector>

#include <libcamera/camera.h>
#include <libcamera/camera_manager.h>
#include <libcamera/formats.h>
#include <libcamera/framebuffer.h>
#include <libcamera/framebuffer_allocator.h>
#include <libcamera/request.h>
#include <libcamera/stream.h>
#include <libcamera/version.h>

#if !defined(LIBCAMERA_VERSION_MAJOR) || !defined(LIBCAMERA_VERSION_MINOR)
#error "libcamera/version.h gave no LIBCAMERA_VERSION_MAJOR/MINOR"
#endif
#define IA_LC_VERSION (LIBCAMERA_VERSION_MAJOR * 10000 + LIBCAMERA_VERSION_MINOR * 100 + LIBCAMERA_VERSION_PATCH)
static_assert(IA_LC_VERSION >= 3, "libcamera 0.0.3 or later");

using namespace libcamera;

/* Our fourccs are libcamera's. */
static_assert(ia_lc::kFourcc[IA_LIBCAMERA_YUV420] == formats::YUV420.fourcc(), "YUV420");
static_assert(ia_lc::kFourcc[IA_LIBCAMERA_NV12] == formats::NV12.fourcc(), "NV12");
static_assert(ia_lc::kFourcc[IA_LIBCAMERA_NV21] == formats::NV21.fourcc(), "NV21");
static_assert(ia_lc::kFourcc[IA_LIBCAMERA_YVU420] == formats::YVU420.fourcc(), "YVU420");
static_assert(ia_lc::kFourcc[IA_LIBCAMERA_YUYV] == formats::YUYV.fourcc(), "YUYV");
static_assert(ia_lc::kFourcc[IA_LIBCAMERA_UYVY] == formats::UYVY.fourcc(), "UYVY");
static_assert(ia_lc::kFourcc[IA_LIBCAMERA_GREY] == formats::R8.fourcc(), "R8");

namespace {

/* ---- the one camera manager of the process, shared by the handles ---- */
std::mutex g_mgr_mutex;
CameraManager *g_mgr = nullptr;
int g_mgr_refs = 0;

void quiet_logging_once()
{
    /* libcamera's logger reads this when it is created (on first use, in
     * the first manager); overwrite off: the user's setting wins. */
    static bool done = false;
    if (done) return;
    done = true;
    if (!getenv("LIBCAMERA_LOG_LEVELS")) setenv("LIBCAMERA_LOG_LEVELS", "*:ERROR", 0);
}

/* A started manager, or nullptr with the reason in *why. */
CameraManager *manager_get(std::string *why)
{
    std::lock_guard<std::mutex> lk(g_mgr_mutex);
    if (g_mgr) {
        g_mgr_refs++;
        return g_mgr;
    }
    quiet_logging_once();
    std::unique_ptr<CameraManager> m(new CameraManager());
    int ret = m->start();
    if (ret < 0) {
        *why = std::string("camera manager failed to start: ") + strerror(-ret);
        return nullptr; /* ~CameraManager stops what started */
    }
    g_mgr = m.release();
    g_mgr_refs = 1;
    return g_mgr;
}

void manager_put()
{
    std::lock_guard<std::mutex> lk(g_mgr_mutex);
    if (!g_mgr || --g_mgr_refs > 0) return;
    g_mgr->stop();
    delete g_mgr; /* joins libcamera's thread */
    g_mgr = nullptr;
}

struct Mapping {
    void *base = nullptr;  /* mmap of the luma plane's dmabuf from offset 0 */
    size_t len = 0;
    const uint8_t *luma = nullptr; /* base + the plane's offset */
    size_t luma_len = 0;           /* the plane's length */
};

std::string errno_text(int ret)
{
    return strerror(ret < 0 ? -ret : ret);
}

} /* namespace */

struct ia_libcamera {
    CameraManager *mgr = nullptr; /* one reference on the shared manager */
    std::shared_ptr<Camera> camera;
    bool acquired = false, started = false, connected = false;
    std::unique_ptr<CameraConfiguration> config;
    Stream *stream = nullptr;
    std::unique_ptr<FrameBufferAllocator> allocator;
    std::map<const FrameBuffer *, Mapping> maps;
    std::vector<std::unique_ptr<Request>> requests;
    ia_lc::HandoffQueue<Request *> done;
    std::string id;
    int width = 0, height = 0;
    unsigned int stride = 0;
    ia_libcamera_format format = IA_LIBCAMERA_NFORMATS;

    /* libcamera's thread. */
    void request_completed(Request *r) { done.push(r); }
    void disconnected() { done.close(); }

    void teardown();
};

void ia_libcamera::teardown()
{
    if (camera && started) camera->stop(); /* cancels what is queued (signals run here) */
    started = false;
    if (camera && connected) {
        camera->requestCompleted.disconnect(this, &ia_libcamera::request_completed);
        camera->disconnected.disconnect(this, &ia_libcamera::disconnected);
        connected = false;
    }
    done.drain();
    requests.clear();
    for (auto &kv : maps)
        if (kv.second.base) munmap(kv.second.base, kv.second.len);
    maps.clear();
    if (allocator && stream) allocator->free(stream);
    allocator.reset();
    config.reset();
    stream = nullptr;
    if (camera && acquired) camera->release();
    acquired = false;
    camera.reset(); /* before the manager stops: it wants every reference back */
    if (mgr) manager_put();
    mgr = nullptr;
}

namespace {

/* ia_port_fail with a C++ string. */
ia_status fail(char *err, size_t errlen, ia_status st, const std::string &msg)
{
    return ia_port_fail(err, errlen, st, "libcamera", "%s", msg.c_str());
}

std::unique_ptr<CameraConfiguration> viewfinder_config(Camera &cam)
{
    /* An lvalue vector: `const StreamRoles &` (0.0.x), Span<const
     * StreamRole> (0.1+) and std::span all take it (see the top). */
    const std::vector<StreamRole> roles{ StreamRole::Viewfinder };
    return cam.generateConfiguration(roles);
}

std::string offered_text(const StreamConfiguration &sc)
{
    std::string s;
    for (const PixelFormat &pf : sc.formats().pixelformats()) {
        if (!s.empty()) s += ", ";
        s += pf.toString();
    }
    return s.empty() ? std::string("none listed") : s;
}

/* Row bytes of the luma plane. */
size_t row_bytes(ia_libcamera_format f, int width)
{
    return (f == IA_LIBCAMERA_YUYV || f == IA_LIBCAMERA_UYVY) ? 2u * (size_t)width : (size_t)width;
}

ia_status open_impl(ia_libcamera *c, const char *want, int width, int height, char *err,
                    size_t errlen)
{
    std::string why;
    c->mgr = manager_get(&why);
    if (!c->mgr) return fail(err, errlen, IA_ERR_IO, why);

    std::vector<std::shared_ptr<Camera>> cams = c->mgr->cameras();
    std::vector<std::string> ids;
    for (const auto &cam : cams) ids.push_back(cam->id());
    int k = ia_lc::pick_camera(ids, want, &why);
    if (k < 0) return fail(err, errlen, IA_ERR_IO, why);
    c->camera = cams[(size_t)k];
    c->id = ids[(size_t)k];
    cams.clear();
    const std::string cn = "camera " + c->id;

    int ret = c->camera->acquire();
    if (ret == -EBUSY) return fail(err, errlen, IA_ERR_IO, cn + " is busy");
    if (ret < 0) return fail(err, errlen, IA_ERR_IO, cn + ": acquire failed: " + errno_text(ret));
    c->acquired = true;

    c->config = viewfinder_config(*c->camera);
    if (!c->config || c->config->size() != 1)
        return fail(err, errlen, IA_ERR_IO, cn + ": cannot generate a viewfinder configuration");
    StreamConfiguration &sc = c->config->at(0);
    const Size default_size = sc.size;

    std::vector<ia_libcamera_format> offered;
    const std::vector<PixelFormat> pfs = sc.formats().pixelformats();
    for (const PixelFormat &pf : pfs) {
        ia_libcamera_format f = ia_lc::format_of_fourcc(pf.fourcc());
        if (f != IA_LIBCAMERA_NFORMATS) offered.push_back(f);
    }
    std::vector<ia_libcamera_format> cands = ia_lc::format_candidates(offered, pfs.empty());

    /* The first candidate validate() keeps (possibly at an adjusted size). */
    bool found = false;
    for (ia_libcamera_format f : cands) {
        sc.pixelFormat = PixelFormat(ia_lc::kFourcc[f]);
        sc.size = (width > 0 && height > 0) ? Size((unsigned)width, (unsigned)height) : default_size;
        CameraConfiguration::Status st = c->config->validate();
        if (st == CameraConfiguration::Invalid) continue;
        if (ia_lc::format_of_fourcc(sc.pixelFormat.fourcc()) != f) continue; /* swapped for another */
        c->format = f;
        found = true;
        break;
    }
    if (!found)
        return fail(err, errlen, IA_ERR_UNSUPPORTED,
                    cn + ": no usable pixel format (offers: " + offered_text(sc) + ")");
    if (sc.size.width < 1 || sc.size.height < 1 || sc.size.width > INVANIM_MAX_IMAGE_DIM ||
        sc.size.height > INVANIM_MAX_IMAGE_DIM)
        return fail(err, errlen, IA_ERR_TOO_BIG, cn + ": configured size " + sc.size.toString() +
                                                     " out of range");
    c->width = (int)sc.size.width;
    c->height = (int)sc.size.height;

    ret = c->camera->configure(c->config.get());
    if (ret < 0)
        return fail(err, errlen, IA_ERR_IO, cn + ": configure " + sc.toString() + " failed: " +
                                                errno_text(ret));
    c->stream = sc.stream();
    c->stride = sc.stride;
    if (!c->stream) return fail(err, errlen, IA_ERR_IO, cn + ": configure gave no stream");
    if (c->stride < row_bytes(c->format, c->width))
        return fail(err, errlen, IA_ERR_IO, cn + ": stride " + std::to_string(c->stride) +
                                                " below the row of " + sc.toString());

    c->allocator.reset(new FrameBufferAllocator(c->camera));
    ret = c->allocator->allocate(c->stream);
    if (ret <= 0)
        return fail(err, errlen, IA_ERR_IO, cn + ": buffer allocation failed" +
                                                (ret < 0 ? ": " + errno_text(ret) : std::string()));

    const size_t need = (size_t)c->stride * (size_t)(c->height - 1) + row_bytes(c->format, c->width);
    uint64_t cookie = 0;
    for (const std::unique_ptr<FrameBuffer> &fb : c->allocator->buffers(c->stream)) {
        if (fb->planes().empty()) return fail(err, errlen, IA_ERR_IO, cn + ": a buffer has no plane");
        const FrameBuffer::Plane &p = fb->planes()[0];
        if (p.offset == FrameBuffer::Plane::kInvalidOffset || p.length < need)
            return fail(err, errlen, IA_ERR_IO, cn + ": buffer plane of " + std::to_string(p.length) +
                                                    " bytes too small for " + sc.toString());
        Mapping m;
        m.len = (size_t)p.offset + p.length;
        void *base = mmap(nullptr, m.len, PROT_READ, MAP_SHARED, p.fd.get(), 0);
        if (base == MAP_FAILED)
            return fail(err, errlen, IA_ERR_IO, cn + ": cannot map buffer: " + errno_text(errno));
        m.base = base;
        m.luma = static_cast<const uint8_t *>(base) + p.offset;
        m.luma_len = p.length;
        c->maps[fb.get()] = m;

        std::unique_ptr<Request> r = c->camera->createRequest(cookie++);
        if (!r) return fail(err, errlen, IA_ERR_IO, cn + ": cannot create a request");
        ret = r->addBuffer(c->stream, fb.get());
        if (ret < 0)
            return fail(err, errlen, IA_ERR_IO, cn + ": adding a buffer to a request failed: " +
                                                    errno_text(ret));
        c->requests.push_back(std::move(r));
    }

    c->camera->requestCompleted.connect(c, &ia_libcamera::request_completed);
    c->camera->disconnected.connect(c, &ia_libcamera::disconnected);
    c->connected = true;

    ret = c->camera->start();
    if (ret < 0) return fail(err, errlen, IA_ERR_IO, cn + ": start failed: " + errno_text(ret));
    c->started = true;
    for (const std::unique_ptr<Request> &r : c->requests) {
        ret = c->camera->queueRequest(r.get());
        if (ret < 0)
            return fail(err, errlen, IA_ERR_IO, cn + ": queueing request failed: " + errno_text(ret));
    }
    ia_port_ok(err, errlen);
    return IA_OK;
}

} /* namespace */

extern "C" {

ia_status ia_libcamera_open(ia_libcamera **out, const char *id, int width, int height, char *err,
                            size_t errlen)
{
    if (out) *out = nullptr;
    if (!out || width < 0 || height < 0 || (width == 0) != (height == 0))
        return ia_port_fail(err, errlen, IA_ERR_ARG, "libcamera",
                            "bad arguments (size %dx%d; give both or 0x0)", width, height);
    ia_libcamera *c = new (std::nothrow) ia_libcamera();
    if (!c) return ia_port_fail(err, errlen, IA_ERR_NOMEM, "libcamera", "out of memory");
    ia_status st;
    try {
        st = open_impl(c, id, width, height, err, errlen);
    } catch (const std::bad_alloc &) {
        st = ia_port_fail(err, errlen, IA_ERR_NOMEM, "libcamera", "out of memory");
    } catch (const std::exception &e) {
        st = ia_port_fail(err, errlen, IA_ERR_IO, "libcamera", "%s", e.what());
    } catch (...) {
        st = ia_port_fail(err, errlen, IA_ERR_IO, "libcamera", "unexpected exception");
    }
    if (st != IA_OK) {
        try {
            c->teardown();
        } catch (...) {
        }
        delete c;
        return st;
    }
    *out = c;
    return IA_OK;
}

int ia_libcamera_width(const ia_libcamera *c)
{
    return c ? c->width : 0;
}

int ia_libcamera_height(const ia_libcamera *c)
{
    return c ? c->height : 0;
}

ia_libcamera_format ia_libcamera_pixel_format(const ia_libcamera *c)
{
    return c ? c->format : IA_LIBCAMERA_NFORMATS;
}

const char *ia_libcamera_id(const ia_libcamera *c)
{
    return c ? c->id.c_str() : "";
}

ia_status ia_libcamera_read(ia_libcamera *c, uint8_t *luma, int stride, int timeout_ms, char *err,
                            size_t errlen)
{
    if (!c) return ia_port_fail(err, errlen, IA_ERR_ARG, "libcamera", "no camera handle");
    if (!luma || stride < c->width)
        return ia_port_fail(err, errlen, IA_ERR_ARG, "libcamera",
                            "camera %s: bad luma buffer (stride %d for width %d)", c->id.c_str(),
                            stride, c->width);
    try {
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
        for (;;) {
            int left = -1;
            if (timeout_ms >= 0) {
                auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                              deadline - std::chrono::steady_clock::now())
                              .count();
                left = ms < 0 ? 0 : (int)ms;
            }
            Request *r = nullptr;
            auto got = c->done.pop(&r, left);
            if (got == ia_lc::HandoffQueue<Request *>::Timeout)
                return ia_port_fail(err, errlen, IA_ERR_IO, "libcamera", "no frame within %d ms (camera %s)",
                                    timeout_ms, c->id.c_str());
            if (got == ia_lc::HandoffQueue<Request *>::Closed)
                return ia_port_fail(err, errlen, IA_ERR_IO, "libcamera", "camera %s disconnected",
                                    c->id.c_str());
            ia_status st = IA_ERR_EOF; /* skipped: requeue and wait on */
            if (r->status() == Request::RequestComplete) {
                FrameBuffer *fb = r->findBuffer(c->stream);
                auto it = fb ? c->maps.find(fb) : c->maps.end();
                if (it != c->maps.end() && fb->metadata().status == FrameMetadata::FrameSuccess)
                    st = ia_libcamera_luma(c->format, it->second.luma, it->second.luma_len,
                                           (int)c->stride, c->width, c->height, luma, stride);
            }
            r->reuse(Request::ReuseBuffers);
            int ret = c->camera->queueRequest(r);
            if (ret < 0 && c->done.closed()) {
                /* Gone: a frame already copied is still good; after it,
                 * pop says Closed. */
                if (st == IA_OK) break;
                return ia_port_fail(err, errlen, IA_ERR_IO, "libcamera", "camera %s disconnected",
                                    c->id.c_str());
            }
            if (ret < 0)
                return ia_port_fail(err, errlen, IA_ERR_IO, "libcamera", "camera %s: requeue failed: %s",
                                    c->id.c_str(), strerror(-ret));
            if (st == IA_ERR_EOF) continue;
            if (st != IA_OK)
                return ia_port_fail(err, errlen, IA_ERR_IO, "libcamera",
                                    "camera %s: frame does not fit its buffer (%s)", c->id.c_str(),
                                    ia_strerror(st));
            break;
        }
        ia_port_ok(err, errlen);
        return IA_OK;
    } catch (const std::bad_alloc &) {
        return ia_port_fail(err, errlen, IA_ERR_NOMEM, "libcamera", "out of memory");
    } catch (...) {
        return ia_port_fail(err, errlen, IA_ERR_IO, "libcamera", "unexpected exception");
    }
}

void ia_libcamera_close(ia_libcamera *c)
{
    if (!c) return;
    try {
        c->teardown();
    } catch (...) {
    }
    delete c;
}

ia_status ia_libcamera_list(char *ids, size_t idslen, int *count, char *err, size_t errlen)
{
    if (ids && idslen) ids[0] = '\0';
    if (count) *count = 0;
    std::string why, all;
    int n = 0;
    CameraManager *m = nullptr;
    try {
        m = manager_get(&why);
        if (m) {
            std::vector<std::shared_ptr<Camera>> cams = m->cameras();
            for (const auto &cam : cams) {
                if (n++) all += '\n';
                all += cam->id();
            }
        }
    } catch (...) {
        why = "out of memory";
        n = -1;
    }
    if (m) manager_put();
    if (!m || n < 0) return ia_port_fail(err, errlen, n < 0 ? IA_ERR_NOMEM : IA_ERR_IO, "libcamera", "%s", why.c_str());
    if (ids && idslen) {
        size_t k = all.size() < idslen - 1 ? all.size() : idslen - 1;
        memcpy(ids, all.data(), k);
        ids[k] = '\0';
    }
    if (count) *count = n;
    ia_port_ok(err, errlen);
    return IA_OK;
}

int ia_libcamera_supported(void)
{
    return 1;
}

} /* extern "C" */
