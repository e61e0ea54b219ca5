/* The FMUs' sources compiled into one program, each with FMI2_FUNCTION_PREFIX=<id>_
 * (FMI 2.0, 2.1.1): their fmi2 functions as one table per FMU, so a harness drives any of
 * them through the same code. The controllers linked in are CONTROLLER_FMUS(X), X(id) each:
 * tests/test_sanitizers.py passes every registered law; by default the paper's two. */
#ifndef FMU_API_H
#define FMU_API_H

#include "fmu_table.h"

#define FMU_DECLARE(p, f) fmi2##f##TYPE p##fmi2##f;
#define FMU_POINTER(p, f) p##fmi2##f,

#ifndef CONTROLLER_FMUS
#define CONTROLLER_FMUS(X) X(hinf) X(winf)
#endif
#define FMU_DECLARE_ALL(id) FMU_FUNCTIONS(FMU_DECLARE, id##_)
#define FMU_API(id) static const FmuApi fmu_##id = {#id, FMU_FUNCTIONS(FMU_POINTER, id##_)};
#define FMU_API_ADDRESS(id) &fmu_##id,

FMU_DECLARE_ALL(plant)
CONTROLLER_FMUS(FMU_DECLARE_ALL)
FMU_DECLARE_ALL(mission)

FMU_API(plant)
CONTROLLER_FMUS(FMU_API)
FMU_API(mission)

#endif
