/*
 * port/ia_libcamera_stub.c - ia_libcamera.h for builds without libcamera.
 *
 * The Makefile defines IA_HAVE_LIBCAMERA when it compiles
 * port/ia_libcamera.cpp; this file then compiles to nothing, so the two are
 * never linked together.  Otherwise (no libcamera-dev, no C++ compiler,
 * newlib, bare metal) every function exists and open/list say why they
 * cannot work.
 */
#include "ia_libcamera.h"

#ifndef IA_HAVE_LIBCAMERA

#define IA__LC_NOSUPPORT "this build has no libcamera support (install libcamera-dev and rebuild)"

ia_status ia_libcamera_open(ia_libcamera **out, const char *id, int width, int height, char *err,
                            size_t errlen)
{
    (void)id; (void)width; (void)height;
    if (out) *out = NULL;
    return ia_port_fail(err, errlen, IA_ERR_UNSUPPORTED, "libcamera", "%s", IA__LC_NOSUPPORT);
}

int ia_libcamera_width(const ia_libcamera *c)
{
    (void)c;
    return 0;
}

int ia_libcamera_height(const ia_libcamera *c)
{
    (void)c;
    return 0;
}

ia_libcamera_format ia_libcamera_pixel_format(const ia_libcamera *c)
{
    (void)c;
    return IA_LIBCAMERA_NFORMATS;
}

const char *ia_libcamera_id(const ia_libcamera *c)
{
    (void)c;
    return "";
}

ia_status ia_libcamera_read(ia_libcamera *c, uint8_t *luma, int stride, int timeout_ms, char *err,
                            size_t errlen)
{
    (void)luma; (void)stride; (void)timeout_ms;
    if (!c) return ia_port_fail(err, errlen, IA_ERR_ARG, "libcamera", "no camera handle");
    return ia_port_fail(err, errlen, IA_ERR_UNSUPPORTED, "libcamera", "%s", IA__LC_NOSUPPORT);
}

void ia_libcamera_close(ia_libcamera *c)
{
    (void)c;
}

ia_status ia_libcamera_list(char *ids, size_t idslen, int *count, char *err, size_t errlen)
{
    if (ids && idslen) ids[0] = '\0';
    if (count) *count = 0;
    return ia_port_fail(err, errlen, IA_ERR_UNSUPPORTED, "libcamera", "%s", IA__LC_NOSUPPORT);
}

int ia_libcamera_supported(void)
{
    return 0;
}

#else
/* ISO C wants at least one declaration in a translation unit. */
typedef int ia__libcamera_stub_unused;
#endif
