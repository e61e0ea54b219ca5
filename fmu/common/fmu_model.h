/* The interface between the shared FMI 2.0 wrapper and one model.
 *
 * A model provides a ModelInfo (its variables and a few hooks); the wrapper owns
 * everything FMI: state machine, argument checks, logging, get/set by value reference,
 * FMU state. All of a model's data lives in one ModelInstance, so instances never share. */
#ifndef FMU_MODEL_H
#define FMU_MODEL_H

#include <math.h>
#include <stddef.h>
#include <string.h>
#ifdef FMU_FMI2_INSIDE
#include "fmi2_inside.h"    /* an FMI 3.0 binary: the FMI 2.0 functions are its inner layer */
#else
#include "fmi2Functions.h"
#endif
#include "time_grid.h"   /* TIME_TOLERANCE, STEP_FRACTION, ROUND_OFF_ULPS: written by the build
                            from cosim/time_grid.py */

/* FMI 2.0 (2.1.1): with FMI2_FUNCTION_PREFIX defined, every fmi2 function takes the prefix, so
 * the sources of several FMUs link into one program. (fmpy's fmi2Functions.h ignores the
 * prefix; this restores the standard mapping.) The symbols our C files share with each other
 * take the same prefix, for the same reason; everything else is static. */
#ifdef FMI2_FUNCTION_PREFIX
#define FMU_PASTE_(a, b) a##b
#define FMU_PASTE(a, b) FMU_PASTE_(a, b)
#undef fmi2FullName
#define fmi2FullName(name) FMU_PASTE(FMI2_FUNCTION_PREFIX, name)
#endif
#define FMU_SHARED(name) fmi2FullName(name)
#define model_info FMU_SHARED(model_info)
#define controller_law FMU_SHARED(controller_law)
#define log_error FMU_SHARED(log_error)
#define log_event FMU_SHARED(log_event)
#define check_finite FMU_SHARED(check_finite)
#define real_out_of_range FMU_SHARED(real_out_of_range)
#define log_categories_set FMU_SHARED(log_categories_set)
#define fmu_state_size FMU_SHARED(fmu_state_size)
#define fmu_state_get FMU_SHARED(fmu_state_get)
#define fmu_state_set FMU_SHARED(fmu_state_set)
#define fmu_state_free FMU_SHARED(fmu_state_free)
#define fmu_state_free_all FMU_SHARED(fmu_state_free_all)
#define fmu_state_owned FMU_SHARED(fmu_state_owned)
#define fmu_state_serialize FMU_SHARED(fmu_state_serialize)
#define fmu_state_deserialize FMU_SHARED(fmu_state_deserialize)

typedef enum {
    CAUSALITY_PARAMETER,
    CAUSALITY_CALCULATED_PARAMETER,
    CAUSALITY_INPUT,
    CAUSALITY_OUTPUT,
    CAUSALITY_LOCAL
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
    /* Optional (NULL: providesDirectionalDerivative="false"): derivative[i] = sum over j of
       d unknown[i] / d known[j] * seed[j]. The wrapper has checked the state, the pointers,
       that each unknown is an output and each known an input, and that no known is listed
       twice; seed and derivative may be the same array (read every seed before writing). */
    fmi2Status (*directional_derivative)(ModelInstance *inst, const fmi2ValueReference unknown[],
                                         size_t n_unknown, const fmi2ValueReference known[],
                                         size_t n_known, const double seed[], double derivative[]);
    /* The interfaces whose element says providesDirectionalDerivative="true" (INTERFACE_* bits).
       In co-simulation the unknowns are outputs and the knowns inputs; in Model Exchange the
       unknowns may also be derivatives and the knowns states. */
    unsigned directional_derivative_in;
    /* Model Exchange (n_states = 0: co-simulation only, and fmi2Instantiate refuses it). The
       states are the n_states Real variables from states_vr on; derivative_vr[i] is the value
       reference of state i's derivative, a variable too (it may itself be a state). */
    size_t n_states;
    fmi2ValueReference states_vr;
    const fmi2ValueReference *derivative_vr;
    size_t n_event_indicators;
    /* Optional (NULL): 1, with the reason in why, if a saved state's internal values cannot be
       this model's at the state's start time and time (e.g. a counter far from the time),
       checked once each value is finite and each variable within its limits. reals and
       internal point into the state's bytes: read them with stored_double. */
    int (*invalid_internal)(const unsigned char *reals, const unsigned char *internal,
                            double start_time, double time, char *why, size_t size);
    /* Write the derivative variables for the current time, states and inputs (called lazily,
       before a get that needs them); fmi2Discard where they are not finite. */
    fmi2Status (*derivatives)(ModelInstance *inst);
    /* z[0 .. n_event_indicators - 1] at the current time, states and inputs. */
    fmi2Status (*event_indicators)(ModelInstance *inst, double z[]);
    /* Optional (NULL: none): update the discrete states held between events from the current
       values, at fmi2NewDiscreteStates and on entering continuous-time mode. */
    fmi2Status (*update_discrete)(ModelInstance *inst);
} ModelInfo;

enum {
    INTERFACE_CO_SIMULATION = 1 << 0,
    INTERFACE_MODEL_EXCHANGE = 1 << 1
};

extern const ModelInfo model_info;

typedef enum {
    STATE_START = 1 << 0,
    STATE_INSTANTIATED = 1 << 1,
    STATE_INITIALIZATION = 1 << 2,
    STATE_STEP_COMPLETE = 1 << 3,
    STATE_STEP_FAILED = 1 << 4,
    STATE_TERMINATED = 1 << 5,
    STATE_ERROR = 1 << 6,
    STATE_EVENT_MODE = 1 << 7,        /* Model Exchange only */
    STATE_CONTINUOUS_TIME = 1 << 8    /* Model Exchange only */
} InstanceState;

/* The states an instance of each interface can be in (an FMU state restores only into these). */
#define STATES_CO_SIMULATION (STATE_INSTANTIATED | STATE_INITIALIZATION | STATE_STEP_COMPLETE | \
                              STATE_STEP_FAILED | STATE_TERMINATED | STATE_ERROR)
#define STATES_MODEL_EXCHANGE (STATE_INSTANTIATED | STATE_INITIALIZATION | STATE_EVENT_MODE | \
                               STATE_CONTINUOUS_TIME | STATE_TERMINATED | STATE_ERROR)

/* Log categories of modelDescription.xml, as bits of ModelInstance.log_categories. Errors are
 * reported whatever the setting: each explains an fmi2Error. */
enum {
    LOG_EVENTS = 1 << 0,          /* "logEvents": instantiation, one-time notices */
    LOG_STATUS_ERROR = 1 << 1,    /* "logStatusError" */
    LOG_ALL_CATEGORIES = LOG_EVENTS | LOG_STATUS_ERROR   /* "logAll" */
};

typedef struct StateNode StateNode;   /* an FMU state of this instance (fmu_state.c) */

struct ModelInstance {
    char *name;
    fmi2CallbackFunctions cb;
    unsigned log_categories;     /* LOG_* bits enabled */
    unsigned notices_logged;     /* bits a model uses to log a notice once per instance */
    StateNode *states;           /* every FMU state made for this instance, freed with it */
    fmi2Type type;               /* fmi2CoSimulation or fmi2ModelExchange, for its lifetime */
    InstanceState state;
    double start_time;
    double time;
    double last_step;    /* the last accepted communication step; INFINITY before one */
    double *r;           /* real variables, by value reference */
    int *b;              /* boolean variables, by value reference */
    double *internal;    /* model state that is not a variable */
    void *scratch;
    void *model_data;    /* constant data loaded from resources/, not part of the FMU state */
    int outputs_dirty;
    int derivatives_dirty;     /* the derivative variables are not those of the current values */
    int terminated_by_model;   /* reported by fmi2GetBooleanStatus(fmi2Terminated) */
};

/* Logging: errors go to the environment always, events only with "logEvents" enabled. */
void log_error(ModelInstance *inst, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
void log_event(ModelInstance *inst, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* fmi2SetDebugLogging's rule: categories on or off, none listed meaning all; 0, or logs and
   returns fmi2Error for a name that is not a category. */
fmi2Status log_categories_set(ModelInstance *inst, int on, size_t n, const fmi2String names[]);

/* 0 if v may be stored in var (finite, within min/max, > 0 if positive), else 1 with the
   reason, and the limit it breaks, in why. */
int real_out_of_range(const RealVariable *var, double v, char *why, size_t size);

/* 1 if every value is finite; else logs "<function>: <name> = <value>: ..." and returns 0. */
int check_finite(ModelInstance *inst, const char *function, const double *values,
                 size_t n, size_t first_vr);

/* The i-th double of a saved state's bytes, which need not be aligned. */
static inline double stored_double(const unsigned char *bytes, size_t i)
{
    double v;
    memcpy(&v, bytes + i * sizeof v, sizeof v);
    return v;
}

/* Half-width of "the same instant as t" where instants are `spacing` apart (a step, a sampling
   period; INFINITY: no spacing known): the round-off of sums of steps, relative to t (absolute
   below 1 s), and never more than a fraction of the spacing, so that at any time a step or a
   sample period apart is never the same instant. */
static inline double time_tolerance(double t, double spacing)
{
    return fmin(TIME_TOLERANCE * fmax(1.0, fabs(t)), STEP_FRACTION * spacing);
}

/* 1 if instants `spacing` apart cannot be told apart near t: the tolerance would not cover the
   round-off of forming t (a few units in its last place), e.g. a 1e-5-s step at t = 1.7e9 s. */
static inline int too_short_at(double t, double spacing)
{
    double ulp = nextafter(fabs(t), INFINITY) - fabs(t);
    return time_tolerance(t, spacing) < ROUND_OFF_ULPS * ulp;
}

#endif
