/* The four FMUs' sources compiled into one program, each with FMI2_FUNCTION_PREFIX=<id>_
 * (FMI 2.0, 2.1.1): their fmi2 functions as one table per FMU, so a harness drives any of
 * them through the same code. */
#ifndef FMU_API_H
#define FMU_API_H

#include "fmi2FunctionTypes.h"

#define FMU_FUNCTIONS(X, p) \
    X(p, GetTypesPlatform) X(p, GetVersion) X(p, SetDebugLogging) X(p, Instantiate) \
    X(p, FreeInstance) X(p, SetupExperiment) X(p, EnterInitializationMode) \
    X(p, ExitInitializationMode) X(p, Terminate) X(p, Reset) X(p, GetReal) X(p, GetInteger) \
    X(p, GetBoolean) X(p, GetString) X(p, SetReal) X(p, SetInteger) X(p, SetBoolean) \
    X(p, SetString) X(p, GetFMUstate) X(p, SetFMUstate) X(p, FreeFMUstate) \
    X(p, SerializedFMUstateSize) X(p, SerializeFMUstate) X(p, DeSerializeFMUstate) \
    X(p, GetDirectionalDerivative) X(p, SetRealInputDerivatives) \
    X(p, GetRealOutputDerivatives) X(p, DoStep) X(p, CancelStep) X(p, GetStatus) \
    X(p, GetRealStatus) X(p, GetIntegerStatus) X(p, GetBooleanStatus) X(p, GetStringStatus)

#define FMU_FIELD(p, f) fmi2##f##TYPE *f;
#define FMU_DECLARE(p, f) fmi2##f##TYPE p##fmi2##f;
#define FMU_POINTER(p, f) p##fmi2##f,

typedef struct {
    const char *id;
    FMU_FUNCTIONS(FMU_FIELD, )
} FmuApi;

FMU_FUNCTIONS(FMU_DECLARE, plant_)
FMU_FUNCTIONS(FMU_DECLARE, hinf_)
FMU_FUNCTIONS(FMU_DECLARE, winf_)
FMU_FUNCTIONS(FMU_DECLARE, mission_)

static const FmuApi fmu_plant = {"plant", FMU_FUNCTIONS(FMU_POINTER, plant_)};
static const FmuApi fmu_hinf = {"hinf", FMU_FUNCTIONS(FMU_POINTER, hinf_)};
static const FmuApi fmu_winf = {"winf", FMU_FUNCTIONS(FMU_POINTER, winf_)};
static const FmuApi fmu_mission = {"mission", FMU_FUNCTIONS(FMU_POINTER, mission_)};

#endif
