/* Calling CasADi-generated functions: argument and work buffers sized by the build
 * (SCRATCH_* in model_variables.h, the maxima over the model's generated functions). */
#ifndef GENERATED_CALL_H
#define GENERATED_CALL_H

#include "model_generated.h"
#include "model_variables.h"

/* A compile-time check (C99 has no _Static_assert): a false condition is a negative array size. */
#define STATIC_CHECK(name, condition) typedef char name[(condition) ? 1 : -1]

typedef int (*GeneratedFunction)(const casadi_real **arg, casadi_real **res, casadi_int *iw,
                                 casadi_real *w, int mem);

typedef struct {
    const casadi_real *arg[SCRATCH_ARG];
    casadi_real *res[SCRATCH_RES];
    casadi_int iw[SCRATCH_IW];
    casadi_real w[SCRATCH_W];
} Scratch;

#endif
