/*
 * port/ia_libcamera_luma.c - the parts of ia_libcamera.h that need no
 * libcamera: format names and the luma copy (pure; built everywhere,
 * with or without libcamera, bare metal included).
 */
#include "ia_libcamera.h"

#include <string.h>

const char *ia_libcamera_format_name(ia_libcamera_format fmt)
{
    static const char *const names[IA_LIBCAMERA_NFORMATS] = {
        "YUV420", "NV12", "NV21", "YVU420", "YUYV", "UYVY", "R8"
    };
    if ((unsigned)fmt >= (unsigned)IA_LIBCAMERA_NFORMATS) return "?";
    return names[fmt];
}

ia_status ia_libcamera_luma(ia_libcamera_format fmt, const uint8_t *src, size_t src_len,
                            int src_stride, int width, int height, uint8_t *luma, int stride)
{
    size_t row_bytes, need;
    int y;
    if (!src || !luma || width < 1 || height < 1 || width > INVANIM_MAX_IMAGE_DIM ||
        height > INVANIM_MAX_IMAGE_DIM || stride < width ||
        (unsigned)fmt >= (unsigned)IA_LIBCAMERA_NFORMATS)
        return IA_ERR_ARG;
    row_bytes = (fmt == IA_LIBCAMERA_YUYV || fmt == IA_LIBCAMERA_UYVY) ? 2u * (size_t)width
                                                                       : (size_t)width;
    if (src_stride < 0 || (size_t)src_stride < row_bytes) return IA_ERR_ARG;
    /* At most 16383 * (2^31 - 1) + 32768: fits a 64-bit size_t; on a 32-bit
     * one the product is checked before it is formed. */
    if ((size_t)(height - 1) > ((size_t)-1 - row_bytes) / (size_t)src_stride)
        return IA_ERR_TRUNCATED;
    need = (size_t)src_stride * (size_t)(height - 1) + row_bytes;
    if (src_len < need) return IA_ERR_TRUNCATED;

    for (y = 0; y < height; y++) {
        const uint8_t *s = src + (size_t)y * (size_t)src_stride;
        uint8_t *d = luma + (size_t)y * (size_t)stride;
        int x;
        switch (fmt) {
        case IA_LIBCAMERA_YUYV:
            for (x = 0; x < width; x++) d[x] = s[2 * x];
            break;
        case IA_LIBCAMERA_UYVY:
            for (x = 0; x < width; x++) d[x] = s[2 * x + 1];
            break;
        default: /* the planar formats and GREY: the first plane is the luma */
            memcpy(d, s, (size_t)width);
            break;
        }
    }
    return IA_OK;
}
