/* Instance helpers shared by every FMU: logging, value checks. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmu_model.h"

static void log_message(ModelInstance *inst, fmi2Status status, const char *category,
                        const char *fmt, va_list args)
{
    char buffer[512];
    if (!inst || !inst->cb.logger) return;
    vsnprintf(buffer, sizeof buffer, fmt, args);
    inst->cb.logger(inst->cb.componentEnvironment, inst->name, status, category, "%s", buffer);
}

void log_error(ModelInstance *inst, const char *fmt, ...)
{
    va_list args;
    va_start(args, fmt);
    log_message(inst, fmi2Error, "logStatusError", fmt, args);
    va_end(args);
}

void log_event(ModelInstance *inst, const char *fmt, ...)
{
    va_list args;
    if (!inst || !(inst->log_categories & LOG_EVENTS)) return;
    va_start(args, fmt);
    log_message(inst, fmi2OK, "logEvents", fmt, args);
    va_end(args);
}

static const struct {
    const char *name;
    unsigned bits;
} log_category_names[] = {
    {.name = "logEvents", .bits = LOG_EVENTS},
    {.name = "logStatusError", .bits = LOG_STATUS_ERROR},
    {.name = "logAll", .bits = LOG_ALL_CATEGORIES},
    /* FMI 2.0's other standard categories (2.2.4): an importer may switch them for any FMU;
       this one logs nothing under them, so they switch nothing. */
    {.name = "logStatusWarning", .bits = 0},
    {.name = "logStatusDiscard", .bits = 0},
    {.name = "logStatusFatal", .bits = 0},
    {.name = "logStatusPending", .bits = 0},
    {.name = "logSingularLinearSystems", .bits = 0},
    {.name = "logNonlinearSystems", .bits = 0},
    {.name = "logDynamicStateSelection", .bits = 0},
};

fmi2Status log_categories_set(ModelInstance *inst, int on, size_t n, const fmi2String names[])
{
    unsigned bits = n == 0 ? LOG_ALL_CATEGORIES : 0;
    for (size_t i = 0; i < n; i++) {
        size_t k = 0, count = sizeof log_category_names / sizeof log_category_names[0];
        while (k < count && !(names[i] && strcmp(names[i], log_category_names[k].name) == 0)) k++;
        if (k == count) {
            log_error(inst, "fmi2SetDebugLogging: categories[%llu] = '%s' is not a log category "
                            "(logEvents, logStatusError, logAll, or one of FMI 2.0's standard names)",
                      (unsigned long long)i, names[i] ? names[i] : "(null)");
            return fmi2Error;
        }
        bits |= log_category_names[k].bits;
    }
    /* A list switches exactly those categories; no list switches all of them. */
    if (on) inst->log_categories = n == 0 ? bits : (inst->log_categories | bits);
    else inst->log_categories &= ~bits;
    return fmi2OK;
}

int real_out_of_range(const RealVariable *var, double v, char *why, size_t size)
{
    if (!isfinite(v)) snprintf(why, size, "not a finite number");
    else if (var->positive && !(v > 0)) snprintf(why, size, "must be positive");
    else if (v < var->min) snprintf(why, size, "below its minimum %g", var->min);
    else if (v > var->max) snprintf(why, size, "above its maximum %g", var->max);
    else return 0;
    return 1;
}

int check_finite(ModelInstance *inst, const char *function, const double *values, size_t n,
                 size_t first_vr)
{
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(values[i])) {
            log_error(inst, "%s: %s = %g at t = %.17g: not a finite number", function,
                      model_info.reals[first_vr + i].name, values[i], inst->time);
            return 0;
        }
    }
    return 1;
}
