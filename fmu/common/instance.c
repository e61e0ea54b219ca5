/* Instance helpers shared by every FMU: logging, value checks, step counting. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>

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

void log_debug(ModelInstance *inst, const char *fmt, ...)
{
    va_list args;
    if (!inst || !inst->logging_on) return;
    va_start(args, fmt);
    log_message(inst, fmi2OK, "logAll", fmt, args);
    va_end(args);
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

long whole_steps(ModelInstance *inst, const char *function, const char *what, double h,
                 const char *unit_name, double h_unit)
{
    double ratio = h / h_unit;
    double n = floor(ratio + 0.5);
    /* A step that is a multiple up to round-off (1e-9 relative) is accepted. */
    if (n < 1 || fabs(ratio - n) > 1e-9 * n || n > 1e12) {
        log_error(inst, "%s: %s = %.17g is not a whole multiple of %s = %.17g", function, what, h,
                  unit_name, h_unit);
        return 0;
    }
    return (long)n;
}
