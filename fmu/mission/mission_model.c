/* The mission FMU: plays a scenario's reference (a piecewise quintic in time, the same
 * coefficients the Python master evaluates) and its disturbance schedule, from
 * resources/mission_table.txt written by the mission generator (cosim/mission.py). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model_variables.h"

#define TABLE_FILE "mission_table.txt"
#define CHANNELS 7
#define ORDER 6    /* quintic: six coefficients, highest degree first */
#define DISTURBANCE_WIDTH 11   /* start, end, delta[9] */

typedef struct {
    long n;             /* intervals */
    double *breaks;     /* n + 1, increasing */
    double *coef;       /* n * CHANNELS * ORDER */
    long n_dist;
    double *dist;       /* n_dist * DISTURBANCE_WIDTH */
} MissionTable;

static int hex_digit(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* 1 if s begins with prefix, ASCII letters in either case: a URI's scheme and host are
   case-insensitive (RFC 3986, 3.1 and 3.2.2), so FILE:/a and file://LocalHost/a are file URIs. */
static int starts_with_any_case(const char *s, const char *prefix)
{
    for (; *prefix; s++, prefix++) {
        char a = *s, b = *prefix;
        if (a >= 'A' && a <= 'Z') a = (char)(a - 'A' + 'a');
        if (a != b) return 0;   /* the prefix is lower case; the end of s differs from it too */
    }
    return 1;
}

/* file:///a/b, file:/a/b or file://localhost/a/b -> /a/b, with %XX decoded, the scheme and host
   in any case; on Windows file:///C:/a/b -> C:/a/b (RFC 8089, E.2: the drive letter follows the
   root's slash). 0 for anything else: another scheme, a '%' without two hex digits, an encoded
   NUL, a path too long. */
static int uri_to_path(const char *uri, char *path, size_t size)
{
    const char *p = uri;
    if (starts_with_any_case(p, "file://localhost/")) p += 16;
    else if (starts_with_any_case(p, "file:///")) p += 7;
    else if (starts_with_any_case(p, "file:/")) p += 5;
    else return 0;
    size_t k = 0;
    while (*p && k + 1 < size) {
        if (*p == '%') {
            /* p[1] is read only if it is not the end, p[2] only if p[1] is a digit */
            int high = hex_digit(p[1]), low = high < 0 ? -1 : hex_digit(p[2]);
            if (low < 0 || (high == 0 && low == 0)) return 0;
            path[k++] = (char)(high * 16 + low);
            p += 3;
        } else {
            path[k++] = *p++;
        }
    }
    path[k] = '\0';
#ifdef _WIN32
    if (k >= 3 && path[0] == '/' && path[2] == ':' &&
        ((path[1] >= 'A' && path[1] <= 'Z') || (path[1] >= 'a' && path[1] <= 'z')))
        memmove(path, path + 1, k);    /* k bytes: the rest and its terminating NUL */
#endif
    return *p == '\0';
}

static void free_table(ModelInstance *inst)
{
    MissionTable *t = inst->model_data;
    if (!t) return;
    inst->cb.freeMemory(t->breaks);
    inst->cb.freeMemory(t->coef);
    inst->cb.freeMemory(t->dist);
    inst->cb.freeMemory(t);
    inst->model_data = NULL;
}

static int read_numbers(FILE *f, double *out, long n)
{
    for (long i = 0; i < n; i++)
        if (fscanf(f, "%lf", &out[i]) != 1) return 0;
    return 1;
}

static fmi2Status load_table(ModelInstance *inst, const char *resource_location)
{
    char path[4096];
    size_t used;
    if (!resource_location || !uri_to_path(resource_location, path, sizeof path - 32)) {
        log_error(inst, "fmi2Instantiate: fmuResourceLocation = '%s' is not a file URI "
                        "(file:/path, every %% followed by two hex digits, no %%00)",
                  resource_location ? resource_location : "(null)");
        return fmi2Error;
    }
    used = strlen(path);
    snprintf(path + used, sizeof path - used, "%s%s", used && path[used - 1] == '/' ? "" : "/", TABLE_FILE);
    FILE *f = fopen(path, "r");
    if (!f) {
        log_error(inst, "fmi2Instantiate: mission table %s is missing from resources/", path);
        return fmi2Error;
    }
    MissionTable *t = inst->cb.allocateMemory(1, sizeof(MissionTable));
    inst->model_data = t;
    int version = 0;
    const char *why = NULL;
    if (!t) why = "out of memory";
    else if (fscanf(f, " uam-mission-table %d intervals %ld", &version, &t->n) != 2 || version != 1)
        why = "has no 'uam-mission-table 1' header";
    else if (t->n < 1 || t->n > 10000000) why = "has no intervals";
    if (!why) {
        t->breaks = inst->cb.allocateMemory((size_t)t->n + 1, sizeof(double));
        t->coef = inst->cb.allocateMemory((size_t)t->n * CHANNELS * ORDER, sizeof(double));
        if (!t->breaks || !t->coef) why = "out of memory";
        else if (!read_numbers(f, t->breaks, t->n + 1) ||
                 !read_numbers(f, t->coef, t->n * CHANNELS * ORDER))
            why = "is truncated or holds a non-number";
    }
    for (long i = 0; !why && i < t->n; i++) {
        if (!isfinite(t->breaks[i]) || !(t->breaks[i + 1] > t->breaks[i])) {
            log_error(inst, "fmi2Instantiate: mission table %s: time is not increasing at break %ld "
                            "(t = %g, next %g)", path, i, t->breaks[i], t->breaks[i + 1]);
            fclose(f);
            free_table(inst);
            return fmi2Error;
        }
    }
    if (!why && (fscanf(f, " disturbances %ld", &t->n_dist) != 1 || t->n_dist < 0 || t->n_dist > 100000))
        why = "has no disturbance count";
    if (!why) {
        t->dist = inst->cb.allocateMemory((size_t)t->n_dist * DISTURBANCE_WIDTH + 1, sizeof(double));
        if (!t->dist) why = "out of memory";
        else if (!read_numbers(f, t->dist, t->n_dist * DISTURBANCE_WIDTH)) why = "has a truncated disturbance";
    }
    fclose(f);
    if (why) {
        log_error(inst, "fmi2Instantiate: mission table %s %s", path, why);
        free_table(inst);
        return fmi2Error;
    }
    return fmi2OK;
}

static fmi2Status update_outputs(ModelInstance *inst)
{
    const MissionTable *t = inst->model_data;
    double time = fmin(fmax(inst->time, t->breaks[0]), t->breaks[t->n]);
    long lo = 0, hi = t->n - 1;   /* the interval [breaks[i], breaks[i+1]) holding time */
    while (lo < hi) {
        long mid = (lo + hi + 1) / 2;
        if (t->breaks[mid] <= time) lo = mid;
        else hi = mid - 1;
    }
    double dt = time - t->breaks[lo];
    for (int j = 0; j < CHANNELS; j++) {
        const double *c = &t->coef[(lo * CHANNELS + j) * ORDER];
        double v = 0, d1 = 0, d2 = 0;
        for (int k = 0; k < ORDER; k++) {   /* Horner for the value and both derivatives */
            d2 = d2 * dt + 2 * d1;
            d1 = d1 * dt + v;
            v = v * dt + c[k];
        }
        inst->r[VR_q_r + j] = v;
        inst->r[VR_qd_r + j] = d1;
        inst->r[VR_qdd_r + j] = d2;
    }
    for (int i = 0; i < N_delta; i++) inst->r[VR_delta + i] = 0;
    /* The time is the master's, a little off its grid after many steps (1.0099999999999996 s
       at the 1010th 1-ms step of a master that sums them): an edge within the time tolerance
       of it is reached, as the master's own tick arithmetic has it. */
    double on_grid = inst->time + time_tolerance(inst->time, inst->last_step);
    for (long k = 0; k < t->n_dist; k++) {
        const double *d = &t->dist[k * DISTURBANCE_WIDTH];
        if (d[0] <= on_grid && on_grid < d[1])
            for (int i = 0; i < N_delta; i++) inst->r[VR_delta + i] += d[2 + i];
    }
    return fmi2OK;
}

static fmi2Status initialize(ModelInstance *inst)
{
    return update_outputs(inst);
}

/* The latest time a step may reach (s). At 1e10 s doubles are 2e-6 s apart, about where the
   1-ms communication step can no longer be told apart (fmu_model.h, too_short_at), so no
   master flies a mission there; a step to 1e300 s (or one whose end overflows) would leave an
   instance that no later step can move, and is refused as DBL_MAX is. */
#define MAX_TIME 1e10

static fmi2Status do_step(ModelInstance *inst, double h)
{
    double end = inst->time + h;
    if (!(fabs(end) <= MAX_TIME)) {
        log_error(inst, "fmi2DoStep: communicationStepSize = %g from t = %.17g ends at t = %.17g, "
                        "beyond the %g s this FMU steps to", h, inst->time, end, MAX_TIME);
        return fmi2Error;
    }
    inst->time = end;
    return fmi2OK;
}

const ModelInfo model_info = {
    .identifier = MODEL_IDENTIFIER,
    .guid = MODEL_GUID,
    .n_real = N_REAL,
    .n_boolean = N_BOOLEAN,
    .n_internal = 0,
    .reals = model_reals,
    .booleans = model_booleans,
    .scratch_bytes = 1,
    .initialize = initialize,
    .update_outputs = update_outputs,
    .do_step = do_step,
    .load_resources = load_table,
    .free_resources = free_table,
};
