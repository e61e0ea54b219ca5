/* Calling CasADi-generated functions: argument and work buffers sized by the build
 * (SCRATCH_* in model_variables.h, the maxima over the model's generated functions). */
#ifndef GENERATED_CALL_H
#define GENERATED_CALL_H

#include "model_generated.h"
#include "model_variables.h"

typedef int (*GeneratedFunction)(const casadi_real **arg, casadi_real **res, casadi_int *iw,
                                 casadi_real *w, int mem);

typedef struct {
    const casadi_real *arg[SCRATCH_ARG];
    casadi_real *res[SCRATCH_RES];
    casadi_int iw[SCRATCH_IW];
    casadi_real w[SCRATCH_W];
} Scratch;

#endif
