/*
 * port/ia_port.c - the ports' shared message helpers (see ia_port.h).
 */
#include "ia_port.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

ia_status ia_port_fail(char *err, size_t errlen, ia_status st, const char *name, const char *fmt, ...)
{
    if (err && errlen) {
        size_t nl;
        int n;
        if (!name) name = "(null)";
        nl = strlen(name);
        if (nl > 150)
            n = snprintf(err, errlen, "%.70s...%s: ", name, name + nl - 70);
        else
            n = snprintf(err, errlen, "%s: ", name);
        if (n >= 0 && (size_t)n < errlen) {
            va_list ap;
            va_start(ap, fmt);
            vsnprintf(err + n, errlen - (size_t)n, fmt, ap);
            va_end(ap);
        }
    }
    return st;
}

void ia_port_ok(char *err, size_t errlen)
{
    if (err && errlen) err[0] = 0;
}
