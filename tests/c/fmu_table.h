/* The fmi2 functions of one FMU as a table, so a harness drives any FMU through the same
 * code: filled from prefixed objects linked in (fmu_api.h) or from a loaded binary
 * (fmu_loader.h). Every FMU has all 44: the shared wrapper carries the Model Exchange
 * functions too, and refuses them on a co-simulation instance. */
#ifndef FMU_TABLE_H
#define FMU_TABLE_H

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
    X(p, GetRealStatus) X(p, GetIntegerStatus) X(p, GetBooleanStatus) X(p, GetStringStatus) \
    X(p, EnterEventMode) X(p, NewDiscreteStates) X(p, EnterContinuousTimeMode) \
    X(p, CompletedIntegratorStep) X(p, SetTime) X(p, SetContinuousStates) X(p, GetDerivatives) \
    X(p, GetEventIndicators) X(p, GetContinuousStates) X(p, GetNominalsOfContinuousStates)

#define FMU_FIELD(p, f) fmi2##f##TYPE *f;

typedef struct {
    const char *id;
    FMU_FUNCTIONS(FMU_FIELD, )
} FmuApi;

#endif
