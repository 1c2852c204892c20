/*
 * examples/firmware/fw_main.c - the firmware's main.
 *
 * Bare metal (FW_BARE_METAL, startup.c, fw.ld): runs the pipeline once,
 * printing nothing (fw_result holds the records), then sleeps with the
 * alarm pin as the pipeline left it.  Hosted (the host, or newlib with
 * rdimon semihosting under qemu-arm): the same pipeline prints its lines
 * on stdout, so the two outputs can be compared byte for byte.
 */
#include "fw_pipeline.h"

#ifdef FW_BARE_METAL
int main(void)
{
    (void)fw_run(0);
    for (;;) __asm__ volatile("wfi");
}
#else
#include <stdio.h>

static void emit(const char *line) { puts(line); }

int main(void)
{
    int rc = fw_run(emit);
    fflush(stdout);
    return rc;
}
#endif
