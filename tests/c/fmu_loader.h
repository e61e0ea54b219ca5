/* Load an unzipped FMU's binary for this platform the way an importer does: dlopen (Linux) or
 * LoadLibrary (Windows) of binaries/<platform>/<id>.<so|dll>, every fmi2 function looked up by
 * name, and the resource URI in this platform's form (file:///tmp/x/resources on Linux,
 * file:///C:/x/resources on Windows). */
#ifndef FMU_LOADER_H
#define FMU_LOADER_H

#include <stddef.h>

#include "fmu_table.h"

#if defined(_WIN32) && defined(_WIN64)
#define FMU_PLATFORM "win64"
#define FMU_SUFFIX ".dll"
#elif defined(__linux__) && defined(__x86_64__)
#define FMU_PLATFORM "linux64"
#define FMU_SUFFIX ".so"
#elif defined(__linux__) && defined(__aarch64__)
#define FMU_PLATFORM "aarch64-linux"
#define FMU_SUFFIX ".so"
#else
#error "no binaries/ folder is known for this platform"
#endif

typedef struct {
    void *library;
    FmuApi api;
    char resource_uri[4200];
} LoadedFmu;

/* 0, or prints why to stderr and returns nonzero (the library is then not loaded). */
int fmu_load(const char *unzipped_dir, const char *identifier, LoadedFmu *fmu);
void fmu_unload(LoadedFmu *fmu);

#endif
