/* A sampled controller FMU (hinf, winf): reads q, qd and the reference at multiples of Ts,
 * updates its trapezoidal integral, computes Gamma with its generated law and holds it.
 * Each law adds only its generated function, its tuning block and its tuning check. */
#ifndef SAMPLED_CONTROLLER_H
#define SAMPLED_CONTROLLER_H

#include "generated_call.h"

typedef struct {
    /* The law's generated sample function (SAMPLE_FUNCTION); its arguments are indexed by
       SAMPLE_IN_<name> and SAMPLE_OUT_<name>, generated from the CasADi Function. */
    GeneratedFunction sample;
    size_t tuning_vr;  /* value reference of the first element of the law's tuning vector */
    /* Check the tuning and compute calculated parameters; `function` names the caller. */
    fmi2Status (*prepare)(ModelInstance *inst, const char *function);
    /* Optional (NULL: the tuning vector holds only parameters): the seeds of the calculated
       parameters in the tuning vector from those of the parameters they are computed from;
       seed[] is indexed by value reference. */
    void (*calculated_seeds)(ModelInstance *inst, double seed[]);
} ControllerLaw;

extern const ControllerLaw controller_law;

/* internal[]: the controller state saved with the FMU state */
enum {
    CTRL_INT = 0,        /* integral of e up to the last committed sample, int_{k-1} */
    CTRL_E_PREV = 7,     /* e_{k-1} */
    CTRL_INT_NEXT = 14,  /* int_k of the pending sample */
    CTRL_N_SAMPLES = 21, /* samples committed since the start time */
    CTRL_N_INTERNAL = 22
};

#endif
