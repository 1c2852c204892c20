/* ------------------------------------------------------------------------
 * Body shape and rendering (issue 3, items 5-6).
 *
 * The body is drawn as one capsule per bone: the segment from node j's
 * parent to node j (both from ia_fk's world transforms), swept by a sphere
 * of radius radius[j] (file units; 0 = no capsule, the root never has one).
 * ---------------------------------------------------------------------- */
#ifndef IA_RENDER_H
#define IA_RENDER_H
typedef struct ia_body_shape {
    ia_fix radius[INVANIM_MAX_JOINTS];
} ia_body_shape;

/* The default shape, from the rest pose (the OFFSETs) and its largest
 * extent H (the body's height for a standing skeleton): 0.2 times the
 * bone's length clamped to [0.03 H, 0.055 H]; 0.085 H for the trunk (bones
 * with three or more End Sites below them: spine, chest); 0.055 H for a
 * bone to an End Site pointing up (+Y, the head); none for zero-length
 * bones. */
void ia_body_shape_default(const ia_skeleton *s, ia_body_shape *b);

/* Override radii from text, one joint a line:
 *     # comment (also after a value)
 *     JOINT_NAME RADIUS
 * JOINT_NAME is the node's name as in the skeleton (spaces allowed: the
 * radius is the last field; an End Site is its parent's name plus "_end");
 * RADIUS a non-negative decimal number (digits, optional '.' and fraction)
 * in file units, 0 removing the capsule.  Joints not named keep the radius
 * b already holds (call ia_body_shape_default first).  Errors:
 * IA_ERR_FORMAT with *err_line (1-based, may be NULL) for an unknown joint,
 * a missing or malformed radius, a radius past 32767 or a line longer than
 * INVANIM_MAX_NAME + 64; b is left unchanged on error. */
ia_status ia_body_shape_parse(const ia_skeleton *s, const char *text, size_t len,
                              ia_body_shape *b, int *err_line);

/* Render flags. */
#define IA_RENDER_TEXTURED 1u /* a solid texture fixed to every part */
#define IA_RENDER_STICK 2u    /* only a stick figure, over target's content */

/* The depth buffer: one int32 per pixel (width * height, row-major, no
 * padding) holding the INVERSE depth of the nearest surface drawn,
 * IA_RENDER_ZSCALE / depth (depth in file units along the camera's axis);
 * 0 (nothing drawn, infinitely far) after ia_render_clear.  Nearer is
 * larger.  Bones with an end nearer than IA_RENDER_NEAR are not drawn. */
#define IA_ZBUF_BYTES(w, h) ((size_t)(w) * (size_t)(h) * 4)
#define IA_RENDER_ZSCALE 268435456.0 /* 2^28 */
#define IA_RENDER_NEAR 0.25

/* Fill target with gray (0..255) and zero the depth buffer (either may be
 * NULL; zbuf holds target's width * height entries). */
void ia_render_clear(ia_image *target, int gray, int32_t *zbuf);

/* Draw the body (world[] from ia_fk) seen by c into target (8-bit gray, the
 * camera's width and height, else IA_ERR_ARG) over what target and zbuf
 * already hold.  Pixel (x, y) samples the image point u = x, v = y.
 *
 * Shaded capsules (default): each capsule is drawn as its perspective
 * impostor: a pixel is covered when its distance to the projected segment
 * is below the projected radius f r / depth at the nearest segment point
 * (exactly the silhouette for bones parallel to the image plane and within
 * r^2 / depth^2 otherwise); its depth is the axis depth minus r times the
 * bulge sqrt(1 - (d / rho)^2), z-tested against zbuf; Lambert shading
 * from a fixed light above-left of the camera (gray 40..235).  With
 * IA_RENDER_TEXTURED the albedo is a sum of three sinusoids of the surface
 * point in the parent node's frame (per-node directions and phases), so
 * the texture moves rigidly with the part.
 *
 * IA_RENDER_STICK: lines from every node to its parent and a dot at every
 * node, white (255) with a black outline, over target; zbuf is neither
 * read nor written (may be NULL).  Nodes behind the camera are skipped.
 *
 * IA_RENDER_STICK takes precedence over the capsule flags.  Limits:
 * image sides up to 4096 (else IA_ERR_ARG), f >= 8 pixels; capsules whose
 * ends project farther than 2048 pixels outside the image are skipped.
 *
 * Cost (callgrind, x86-64 -O3): about 200 instructions per pixel of every
 * capsule covering it (overlaps at joints count twice), 40 fewer without
 * the texture; a 320x240 textured frame of a 31-joint CMU skeleton covering
 * 16% of the image takes 4.1 million, 27% 6.5 million.  No heap; under 2
 * KB of stack. */
ia_status ia_render_body(const ia_skeleton *s, const ia_body_shape *b, const ia_xform *world,
                         const ia_camera *c, unsigned flags, ia_image *target, int32_t *zbuf);
#endif /* IA_RENDER_H */
