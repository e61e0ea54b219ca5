/* The interface between the shared FMI 2.0 wrapper and one model.
 *
 * A model provides a ModelInfo (its variables and a few hooks); the wrapper owns
 * everything FMI: state machine, argument checks, logging, get/set by value reference,
 * FMU state. All of a model's data lives in one ModelInstance, so instances never share. */
#ifndef FMU_MODEL_H
#define FMU_MODEL_H

#include <stddef.h>
#include "fmi2Functions.h"

typedef enum {
    CAUSALITY_PARAMETER,
    CAUSALITY_CALCULATED_PARAMETER,
    CAUSALITY_INPUT,
    CAUSALITY_OUTPUT
} Causality;

typedef enum {
    VARIABILITY_FIXED,
    VARIABILITY_TUNABLE,
    VARIABILITY_DISCRETE,
    VARIABILITY_CONTINUOUS
} Variability;

typedef struct {
    const char *name;
    Causality causality;
    Variability variability;
    double start;
    double min;      /* inclusive bounds, checked when a value is set */
    double max;
    int positive;    /* 1: the value must be > 0 */
} RealVariable;

typedef struct {
    const char *name;
    Causality causality;
    Variability variability;
    int start;
} BooleanVariable;

typedef struct ModelInstance ModelInstance;

typedef struct {
    const char *identifier;
    const char *guid;
    size_t n_real;
    size_t n_boolean;
    size_t n_internal;       /* model state that is not a variable; saved with the FMU state */
    const RealVariable *reals;
    const BooleanVariable *booleans;
    size_t scratch_bytes;    /* work memory of the generated code, per instance */
    /* At fmi2ExitInitializationMode: check parameters across variables (log and return
       fmi2Error), then set the initial state and outputs. */
    fmi2Status (*initialize)(ModelInstance *inst);
    /* Bring outputs up to date with the inputs (called lazily before a get). */
    fmi2Status (*update_outputs)(ModelInstance *inst);
    /* Advance from inst->time by h; the model sets inst->time. */
    fmi2Status (*do_step)(ModelInstance *inst, double h);
    /* Optional (NULL): load what the model needs from resources/ at fmi2Instantiate into
       inst->model_data (fmi2Error refuses the instantiation), and release it. */
    fmi2Status (*load_resources)(ModelInstance *inst, const char *resource_location);
    void (*free_resources)(ModelInstance *inst);
} ModelInfo;

extern const ModelInfo model_info;

typedef enum {
    STATE_START = 1 << 0,
    STATE_INSTANTIATED = 1 << 1,
    STATE_INITIALIZATION = 1 << 2,
    STATE_STEP_COMPLETE = 1 << 3,
    STATE_STEP_FAILED = 1 << 4,
    STATE_TERMINATED = 1 << 5,
    STATE_ERROR = 1 << 6
} InstanceState;

struct ModelInstance {
    char *name;
    fmi2CallbackFunctions cb;
    int logging_on;
    InstanceState state;
    double start_time;
    double time;
    double *r;           /* real variables, by value reference */
    int *b;              /* boolean variables, by value reference */
    double *internal;    /* model state that is not a variable */
    void *scratch;
    void *model_data;    /* constant data loaded from resources/, not part of the FMU state */
    int outputs_dirty;
    int terminated_by_model;   /* reported by fmi2GetBooleanStatus(fmi2Terminated) */
};

/* Logging: errors go to the environment always, debug lines only with logging on. */
void log_error(ModelInstance *inst, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
void log_debug(ModelInstance *inst, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* 1 if every value is finite; else logs "<function>: <name> = <value>: ..." and returns 0. */
int check_finite(ModelInstance *inst, const char *function, const double *values,
                 size_t n, size_t first_vr);

/* The number of whole steps of size h_unit in h, or 0 (and log) if h is not a multiple. */
long whole_steps(ModelInstance *inst, const char *function, const char *what, double h,
                 const char *unit_name, double h_unit);

#endif
