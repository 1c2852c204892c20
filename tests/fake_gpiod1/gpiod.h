/*
 * tests/fake_gpiod1/gpiod.h - the part of libgpiod 1.x's <gpiod.h> (1.6, as
 * Debian 12 installs it) that port/ia_gpio.c uses, declared as the real
 * header declares it, so the 1.x backend builds and is tested against
 * tests/fake_gpiod1.c on any machine.  Where the real 1.x header is
 * installed, the Makefile also compiles the fake against that header, which
 * fails if a declaration here has drifted from the real one.
 */
#ifndef IA_FAKE_GPIOD1_H
#define IA_FAKE_GPIOD1_H

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

struct gpiod_chip;
struct gpiod_line;

/* Request flags (GPIOD_BIT(n) is 1UL << n in the real header). */
enum {
    GPIOD_LINE_REQUEST_FLAG_OPEN_DRAIN = (1UL << 0),
    GPIOD_LINE_REQUEST_FLAG_OPEN_SOURCE = (1UL << 1),
    GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW = (1UL << 2)
};

struct gpiod_chip *gpiod_chip_open(const char *path);
void gpiod_chip_close(struct gpiod_chip *chip);
const char *gpiod_chip_name(struct gpiod_chip *chip);
const char *gpiod_chip_label(struct gpiod_chip *chip);
unsigned int gpiod_chip_num_lines(struct gpiod_chip *chip);
struct gpiod_line *gpiod_chip_get_line(struct gpiod_chip *chip, unsigned int offset);
struct gpiod_line *gpiod_chip_find_line(struct gpiod_chip *chip, const char *name);

unsigned int gpiod_line_offset(struct gpiod_line *line);
const char *gpiod_line_consumer(struct gpiod_line *line);
int gpiod_line_update(struct gpiod_line *line);
int gpiod_line_request_output_flags(struct gpiod_line *line, const char *consumer, int flags,
                                    int default_val);
int gpiod_line_set_value(struct gpiod_line *line, int value);
void gpiod_line_release(struct gpiod_line *line);

#ifdef __cplusplus
}
#endif
#endif
