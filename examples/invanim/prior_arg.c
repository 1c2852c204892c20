/*
 * prior_arg.c - the motion-database prior of fit and track (--prior
 * DB.bvh [DB.bvh ...], --prior-weight W, --prior-mode nearest|eigen):
 * every frame of the clips, which must share the fitted skeleton (joints,
 * parents and channels), as pose vectors (ia_db, relative to each joint's
 * mean rotation over them) and their KL expansion.
 */
#include <stdlib.h>
#include <string.h>

#include "cli.h"

/* Every frame of one clip into the database (refs: summed into the
 * references; else added as samples). */
static int prior_clip(const char *sub, const char *path, const ia_skeleton *s, ia_db *db, int refs)
{
    static ia_skeleton c;
    static ia_pose p;
    char *text = NULL;
    size_t len, at;
    int line, ok = 0;
    ia_fix *values = NULL;
    ia_bvh_reader rd;
    ia_bvh_error err;
    ia_status st;
    if (!cli_read_bvh(sub, path, &c, &text, &len, &at, &line)) return 0;
    if (!(values = (ia_fix *)calloc((size_t)c.nchannels + 1, sizeof *values))) {
        fprintf(stderr, "invanim %s: out of memory\n", sub);
        goto done;
    }
    if (!refs) ia_db_new_clip(db);
    ia_bvh_reader_init(&rd, text, len, at, line);
    for (;;) {
        st = ia_bvh_next_frame(&rd, &c, values, &err);
        if (st == IA_ERR_EOF) break;
        if (st != IA_OK) {
            fprintf(stderr, "invanim %s: %s:%d: %s\n", sub, path, err.line, err.msg);
            goto done;
        }
        ia_pose_from_channels(s, values, &p);
        if (refs) ia_db_ref_add(db, s, &p);
        else if (ia_db_add(db, s, &p) != IA_OK) {
            fprintf(stderr, "invanim %s: --prior: more than %d frames\n", sub, db->max);
            goto done;
        }
    }
    ok = 1;
done:
    free(values);
    free(text);
    return ok;
}

int cli_prior_load(const char *sub, const char *skel_path, const ia_skeleton *s, char **paths, int n,
                   cli_prior *out)
{
    static ia_skeleton c;
    int i, total = 0, k;
    size_t bytes;
    void *kw = NULL;
    ia_status st;
    ia_posevec_layout lay;
    out->mem = NULL;
    for (i = 0; i < n; i++) {
        char *text = NULL;
        size_t len, at;
        int line, m;
        if (!cli_read_bvh(sub, paths[i], &c, &text, &len, &at, &line)) goto fail;
        free(text);
        m = ia_skeleton_mismatch(s, &c);
        if (m >= 0) {
            fprintf(stderr,
                    "invanim %s: --prior: %s: joint '%s' is not as in %s (another skeleton: joints, parents and "
                    "channels must match)\n",
                    sub, paths[i], m < c.njoints ? c.j[m].name : s->j[m].name, skel_path);
            goto fail;
        }
        total += c.nframes;
        if (total > INVANIM_DB_MAX_SAMPLES) {
            fprintf(stderr, "invanim %s: --prior: more than %d frames\n", sub, INVANIM_DB_MAX_SAMPLES);
            goto fail;
        }
    }
    if (total < 2) {
        fprintf(stderr, "invanim %s: --prior: the database has %s (", sub, total ? "one frame, fewer than 2" : "no frame");
        for (i = 0; i < n; i++) fprintf(stderr, "%s%s", i ? ", " : "", paths[i]);
        fprintf(stderr, ")\n");
        goto fail;
    }
    st = ia_posevec_layout_default(s, INVANIM_KL_MAX_DIM, &lay);
    if (st) {
        fprintf(stderr, "invanim %s: %s: no pose vector layout: %s\n", sub, skel_path, ia_strerror(st));
        goto fail;
    }
    bytes = ia_db_bytes(total, lay.dim);
    if (!(out->mem = malloc(bytes))) { fprintf(stderr, "invanim %s: out of memory\n", sub); goto fail; }
    st = ia_db_init(&out->db, s, &lay, total, out->mem, bytes);
    if (st) { fprintf(stderr, "invanim %s: --prior: %s\n", sub, ia_strerror(st)); goto fail; }
    for (i = 0; i < n; i++)
        if (!prior_clip(sub, paths[i], s, &out->db, 1)) goto fail;
    if (ia_db_ref_done(&out->db) != IA_OK) { fprintf(stderr, "invanim %s: --prior: no reference pose\n", sub); goto fail; }
    for (i = 0; i < n; i++)
        if (!prior_clip(sub, paths[i], s, &out->db, 0)) goto fail;
    k = out->db.dim < CLI_PRIOR_DIMS ? out->db.dim : CLI_PRIOR_DIMS;
    if (!(kw = malloc(IA_KL_WORK_BYTES(out->db.dim)))) { fprintf(stderr, "invanim %s: out of memory\n", sub); goto fail; }
    st = ia_db_train(&out->db, k, kw, IA_KL_WORK_BYTES(out->db.dim));
    free(kw);
    if (st) {
        fprintf(stderr, "invanim %s: --prior: the database's KL expansion failed: %s\n", sub, ia_strerror(st));
        goto fail;
    }
    out->pr.db = &out->db;
    out->pr.k = 0;
    return 1;
fail:
    free(out->mem);
    out->mem = NULL;
    return 0;
}

int cli_prior_arg(const char *sub, int argc, char **argv, int *i, cli_prior_opts *o)
{
    const char *a = argv[*i], *v;
    if (!strcmp(a, "--prior")) {
        int before = o->n;
        while (*i + 1 < argc && !(argv[*i + 1][0] == '-' && argv[*i + 1][1])) {
            if (o->n == CLI_PRIOR_MAX_FILES) {
                fprintf(stderr, "invanim %s: --prior: more than %d files\n", sub, CLI_PRIOR_MAX_FILES);
                return -1;
            }
            o->paths[o->n++] = argv[++*i];
        }
        if (o->n == before) {
            fprintf(stderr, "invanim %s: --prior: no BVH file after it\n", sub);
            return -1;
        }
        return 1;
    }
    if (!strcmp(a, "--prior-weight")) {
        if (!(v = cli_value(sub, argc, argv, i)) || !cli_double(sub, "--prior-weight", v, 0.01, 1000, &o->weight))
            return -1;
        return 1;
    }
    if (!strcmp(a, "--prior-mode")) {
        if (!(v = cli_value(sub, argc, argv, i))) return -1;
        if (!strcmp(v, "eigen")) o->mode = IA_PRIOR_EIGEN;
        else if (!strcmp(v, "nearest")) o->mode = IA_PRIOR_NEAREST;
        else {
            fprintf(stderr, "invanim %s: --prior-mode: '%s' is not eigen or nearest\n", sub, v);
            return -1;
        }
        return 1;
    }
    return 0;
}

void cli_prior_free(cli_prior *p)
{
    if (!p) return;
    free(p->mem);
    p->mem = NULL;
}
