/* The four FMUs' sources compiled into one program, each with FMI2_FUNCTION_PREFIX=<id>_
 * (FMI 2.0, 2.1.1): their fmi2 functions as one table per FMU, so a harness drives any of
 * them through the same code. */
#ifndef FMU_API_H
#define FMU_API_H

#include "fmu_table.h"

#define FMU_DECLARE(p, f) fmi2##f##TYPE p##fmi2##f;
#define FMU_POINTER(p, f) p##fmi2##f,

FMU_FUNCTIONS(FMU_DECLARE, plant_)
FMU_FUNCTIONS(FMU_DECLARE, hinf_)
FMU_FUNCTIONS(FMU_DECLARE, winf_)
FMU_FUNCTIONS(FMU_DECLARE, mission_)

static const FmuApi fmu_plant = {"plant", FMU_FUNCTIONS(FMU_POINTER, plant_)};
static const FmuApi fmu_hinf = {"hinf", FMU_FUNCTIONS(FMU_POINTER, hinf_)};
static const FmuApi fmu_winf = {"winf", FMU_FUNCTIONS(FMU_POINTER, winf_)};
static const FmuApi fmu_mission = {"mission", FMU_FUNCTIONS(FMU_POINTER, mission_)};

#endif
