/*
 * tests/y4m_loop.c - a long Y4M stream from a short clip, for soak tests:
 * `y4m_loop CLIP.y4m N` writes CLIP's header, then its frames over and
 * over until N frames, to standard output (the clip is read once);
 * `y4m_loop CLIP.y4m count` prints how many frames CLIP has.  Frames
 * are copied whole, FRAME lines included, so any header the clip has is
 * kept as it is.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(int argc, char **argv)
{
    FILE *f;
    char *buf;
    long len, n, k, hdr, w = 0, h = 0, fsz;
    const char *p;
    if (argc != 3 || ((n = atol(argv[2])) < 1 && strcmp(argv[2], "count"))) {
        fprintf(stderr, "usage: y4m_loop CLIP.y4m N|count\n");
        return 2;
    }
    if (!(f = fopen(argv[1], "rb")) || fseek(f, 0, SEEK_END) || (len = ftell(f)) <= 0 || fseek(f, 0, SEEK_SET)) {
        fprintf(stderr, "y4m_loop: %s: cannot read\n", argv[1]);
        return 1;
    }
    buf = (char *)malloc((size_t)len + 1);
    if (!buf || fread(buf, 1, (size_t)len, f) != (size_t)len) { fprintf(stderr, "y4m_loop: %s: cannot read\n", argv[1]); return 1; }
    fclose(f);
    buf[len] = 0;
    p = memchr(buf, '\n', (size_t)len);
    if (strncmp(buf, "YUV4MPEG2 ", 10) || !p) { fprintf(stderr, "y4m_loop: %s: not a Y4M file\n", argv[1]); return 1; }
    hdr = p - buf + 1;
    {
        const char *q = buf;
        for (; q < p; q++) {
            if (q[0] == ' ' && q[1] == 'W') w = atol(q + 2);
            if (q[0] == ' ' && q[1] == 'H') h = atol(q + 2);
        }
    }
    /* a frame: "FRAME\n" and the planes (mono or 4:2:0, from the header's C tag) */
    fsz = 6 + w * h + (strstr(buf, " Cmono") && strstr(buf, " Cmono") < p ? 0 : 2 * ((w + 1) / 2) * ((h + 1) / 2));
    if (w < 1 || h < 1 || (len - hdr) % fsz || len == hdr) { fprintf(stderr, "y4m_loop: %s: frames of an unexpected size\n", argv[1]); return 1; }
    if (!strcmp(argv[2], "count")) {
        printf("%ld\n", (len - hdr) / fsz);
        return 0;
    }
    fwrite(buf, 1, (size_t)hdr, stdout);
    for (k = 0; k < n; k++) {
        long i = k % ((len - hdr) / fsz);
        if (fwrite(buf + hdr + i * fsz, 1, (size_t)fsz, stdout) != (size_t)fsz) return 1;
    }
    free(buf);
    return fflush(stdout) ? 1 : 0;
}
