/* The FMI 2.0 functions inside an FMI 3.0 binary (built with FMU_FMI2_INSIDE): fmi3_functions.c
 * maps each FMI 3.0 call onto them, so both versions share one state machine and one set of
 * checks. fmi2Functions.h would declare them exported; declared here without that attribute,
 * they stay inside the binary (hidden on ELF, not dllexport-ed on Windows), and the binary
 * exports the fmi3 functions only. */
#ifndef FMI2_INSIDE_H
#define FMI2_INSIDE_H

#include <stdlib.h>
#include "fmi2TypesPlatform.h"
#include "fmi2FunctionTypes.h"

#define fmi2Version "2.0"
#define fmi2FullName(name) name

fmi2CancelStepTYPE fmi2CancelStep;
fmi2CompletedIntegratorStepTYPE fmi2CompletedIntegratorStep;
fmi2DeSerializeFMUstateTYPE fmi2DeSerializeFMUstate;
fmi2DoStepTYPE fmi2DoStep;
fmi2EnterContinuousTimeModeTYPE fmi2EnterContinuousTimeMode;
fmi2EnterEventModeTYPE fmi2EnterEventMode;
fmi2EnterInitializationModeTYPE fmi2EnterInitializationMode;
fmi2ExitInitializationModeTYPE fmi2ExitInitializationMode;
fmi2FreeFMUstateTYPE fmi2FreeFMUstate;
fmi2FreeInstanceTYPE fmi2FreeInstance;
fmi2GetBooleanStatusTYPE fmi2GetBooleanStatus;
fmi2GetBooleanTYPE fmi2GetBoolean;
fmi2GetContinuousStatesTYPE fmi2GetContinuousStates;
fmi2GetDerivativesTYPE fmi2GetDerivatives;
fmi2GetDirectionalDerivativeTYPE fmi2GetDirectionalDerivative;
fmi2GetEventIndicatorsTYPE fmi2GetEventIndicators;
fmi2GetFMUstateTYPE fmi2GetFMUstate;
fmi2GetIntegerStatusTYPE fmi2GetIntegerStatus;
fmi2GetIntegerTYPE fmi2GetInteger;
fmi2GetNominalsOfContinuousStatesTYPE fmi2GetNominalsOfContinuousStates;
fmi2GetRealOutputDerivativesTYPE fmi2GetRealOutputDerivatives;
fmi2GetRealStatusTYPE fmi2GetRealStatus;
fmi2GetRealTYPE fmi2GetReal;
fmi2GetStatusTYPE fmi2GetStatus;
fmi2GetStringStatusTYPE fmi2GetStringStatus;
fmi2GetStringTYPE fmi2GetString;
fmi2GetTypesPlatformTYPE fmi2GetTypesPlatform;
fmi2GetVersionTYPE fmi2GetVersion;
fmi2InstantiateTYPE fmi2Instantiate;
fmi2NewDiscreteStatesTYPE fmi2NewDiscreteStates;
fmi2ResetTYPE fmi2Reset;
fmi2SerializeFMUstateTYPE fmi2SerializeFMUstate;
fmi2SerializedFMUstateSizeTYPE fmi2SerializedFMUstateSize;
fmi2SetBooleanTYPE fmi2SetBoolean;
fmi2SetContinuousStatesTYPE fmi2SetContinuousStates;
fmi2SetDebugLoggingTYPE fmi2SetDebugLogging;
fmi2SetFMUstateTYPE fmi2SetFMUstate;
fmi2SetIntegerTYPE fmi2SetInteger;
fmi2SetRealInputDerivativesTYPE fmi2SetRealInputDerivatives;
fmi2SetRealTYPE fmi2SetReal;
fmi2SetStringTYPE fmi2SetString;
fmi2SetTimeTYPE fmi2SetTime;
fmi2SetupExperimentTYPE fmi2SetupExperiment;
fmi2TerminateTYPE fmi2Terminate;

#endif
