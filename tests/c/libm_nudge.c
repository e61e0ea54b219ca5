/* LD_PRELOAD shim for linux64: sin, cos, sincos and tan return the C library's result moved by
 * one ulp, up or down, as another libm that differs by one ulp on every call would (the
 * measured difference of another platform's libm is at most that, on a few calls in a hundred:
 * tests/test_platforms.py). LIBM_NUDGE=up, down, or a seed (each call's direction pseudo-random).
 * A test tool: its one state is the process's direction stream. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef double unary(double);
typedef void pair(double, double *, double *);
static unary *real_sin, *real_cos, *real_tan;
static pair *real_sincos;
static int mode;          /* +1 up, -1 down, 0 pseudo-random */
static uint64_t stream;   /* xorshift64 */

static void *next(const char *name)
{
    return dlsym(RTLD_NEXT, name);
}

__attribute__((constructor)) static void setup(void)
{
    const char *how = getenv("LIBM_NUDGE");
    void *f;
    f = next("sin"); memcpy(&real_sin, &f, sizeof f);
    f = next("cos"); memcpy(&real_cos, &f, sizeof f);
    f = next("tan"); memcpy(&real_tan, &f, sizeof f);
    f = next("sincos"); memcpy(&real_sincos, &f, sizeof f);
    if (!how || !real_sin || !real_cos || !real_tan || !real_sincos) abort();
    mode = strcmp(how, "up") == 0 ? 1 : strcmp(how, "down") == 0 ? -1 : 0;
    stream = strtoull(how, NULL, 10) * 0x9E3779B97F4A7C15ull + 1;
}

static double nudge(double y)
{
    int up = mode;
    if (!up) {
        stream ^= stream << 13;
        stream ^= stream >> 7;
        stream ^= stream << 17;
        up = (stream >> 32) & 1 ? 1 : -1;
    }
    return nextafter(y, up > 0 ? INFINITY : -INFINITY);
}

double sin(double x) { return nudge(real_sin(x)); }
double cos(double x) { return nudge(real_cos(x)); }
double tan(double x) { return nudge(real_tan(x)); }

void sincos(double x, double *s, double *c)
{
    real_sincos(x, s, c);
    *s = nudge(*s);
    *c = nudge(*c);
}
