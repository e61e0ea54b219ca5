/* Replays a recorded sequence of FMI 2.0 co-simulation calls on one FMU binary and prints
 * what each fmi2GetReal returned: how the cross-check export computes a reference with a
 * binary FMPy cannot load on this machine (the win64 DLL, run under wine), making the very
 * calls FMPy made with the host's binary (cosim/exports/crosscheck_replay.py writes the script).
 *
 * Script, one call per line:
 *   library PATH | instance NAME | guid GUID | resources URI
 *   instantiate | enter | exit | terminate
 *   setup TOLERANCE_DEFINED TOLERANCE START STOP_DEFINED STOP
 *   set N VR VALUE ... | get N VR ... | step T H
 * Usage: call_replay SCRIPT... (each script on its own instance, one process: one wine start).
 * Output: one line of N values (%.17g) per get, and a line "#" after each script. A malformed line
 * (a missing or extra argument, a second instantiate) or any refused call: why on stderr, exit 1. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
#else
#include <dlfcn.h>
#endif

#include "fmi2Functions.h"

#define MAX_VALUES 256
#define MAX_TEXT 4096

struct api {
    fmi2InstantiateTYPE *instantiate;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2DoStepTYPE *do_step;
    fmi2TerminateTYPE *terminate;
    fmi2FreeInstanceTYPE *free_instance;
};

static void *open_library(const char *path)
{
#ifdef _WIN32
    return (void *)LoadLibraryA(path);
#else
    return dlopen(path, RTLD_NOW | RTLD_LOCAL);
#endif
}

static void *symbol(void *library, const char *name)
{
#ifdef _WIN32
    FARPROC f = GetProcAddress((HMODULE)library, name);
    void *p;
    memcpy(&p, &f, sizeof p);    /* a function's address as data, without a cast ISO C forbids */
    return p;
#else
    return dlsym(library, name);
#endif
}

static int load(void *library, struct api *api)
{
    const char *names[] = {"fmi2Instantiate", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
                           "fmi2ExitInitializationMode", "fmi2SetReal", "fmi2GetReal", "fmi2DoStep",
                           "fmi2Terminate", "fmi2FreeInstance"};
    void *found[sizeof names / sizeof names[0]];
    size_t i;
    for (i = 0; i < sizeof names / sizeof names[0]; i++) {
        found[i] = symbol(library, names[i]);
        if (found[i] == NULL) {
            fprintf(stderr, "the library exports no %s\n", names[i]);
            return 0;
        }
    }
    memcpy(&api->instantiate, &found[0], sizeof found[0]);
    memcpy(&api->setup, &found[1], sizeof found[1]);
    memcpy(&api->enter, &found[2], sizeof found[2]);
    memcpy(&api->exit_init, &found[3], sizeof found[3]);
    memcpy(&api->set_real, &found[4], sizeof found[4]);
    memcpy(&api->get_real, &found[5], sizeof found[5]);
    memcpy(&api->do_step, &found[6], sizeof found[6]);
    memcpy(&api->terminate, &found[7], sizeof found[7]);
    memcpy(&api->free_instance, &found[8], sizeof found[8]);
    return 1;
}

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    va_list args;
    (void)env;
    fprintf(stderr, "%s [%s] status %d: ", name, category, (int)status);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

static int refused(const char *call, fmi2Status status)
{
    if (status == fmi2OK)
        return 0;
    fprintf(stderr, "%s returned status %d\n", call, (int)status);
    return 1;
}

static int read_values(char **rest, size_t n, fmi2ValueReference *vr, fmi2Real *value)
{
    size_t i;
    char *end;
    if (n > MAX_VALUES)
        return 0;
    for (i = 0; i < n; i++) {
        vr[i] = (fmi2ValueReference)strtoul(*rest, &end, 10);
        if (end == *rest)
            return 0;
        *rest = end;
        if (value != NULL) {
            value[i] = strtod(*rest, &end);
            if (end == *rest)
                return 0;
            *rest = end;
        }
    }
    return 1;
}

/* 1 if nothing but blanks follows: a call with more arguments than it takes is malformed,
   not cut short silently. */
static int at_end(const char *rest)
{
    return rest[strspn(rest, " \t")] == '\0';
}

static int run_script(const char *file)
{
    static char line[1 << 16];
    char path[MAX_TEXT] = "", name[MAX_TEXT] = "replay", guid[MAX_TEXT] = "", resources[MAX_TEXT] = "";
    fmi2ValueReference vr[MAX_VALUES];
    fmi2Real value[MAX_VALUES];
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    struct api api = {0};
    fmi2Component c = NULL;
    void *library = NULL;
    FILE *script;
    size_t n, i;
    int failed = 0;

    if ((script = fopen(file, "r")) == NULL) {
        fprintf(stderr, "cannot read %s\n", file);
        return 1;
    }
    while (!failed && fgets(line, sizeof line, script) != NULL) {
        char word[32], *rest;
        int used = 0;
        line[strcspn(line, "\r\n")] = '\0';
        if (sscanf(line, "%31s%n", word, &used) != 1)
            continue;
        rest = line + used;
        while (*rest == ' ')
            rest++;
        if (strcmp(word, "library") == 0 || strcmp(word, "instance") == 0 || strcmp(word, "guid") == 0 ||
            strcmp(word, "resources") == 0) {
            char *to = word[0] == 'l' ? path : word[0] == 'i' ? name : word[0] == 'g' ? guid : resources;
            if (strlen(rest) >= MAX_TEXT) {
                fprintf(stderr, "%s: too long\n", word);
                failed = 1;
            } else {
                strcpy(to, rest);
            }
        } else if (strcmp(word, "instantiate") == 0) {
            if (c != NULL) {
                fprintf(stderr, "instantiate: an instance already exists (one per script)\n");
                failed = 1;
            } else if ((library = open_library(path)) == NULL || !load(library, &api)) {
                fprintf(stderr, "cannot load %s\n", path);
                failed = 1;
            } else if ((c = api.instantiate(name, fmi2CoSimulation, guid, resources, &callbacks, fmi2False,
                                            fmi2False)) == NULL) {
                fprintf(stderr, "fmi2Instantiate returned NULL\n");
                failed = 1;
            }
        } else if (c == NULL) {
            fprintf(stderr, "%s before instantiate\n", word);
            failed = 1;
        } else if (strcmp(word, "setup") == 0) {
            int tol_defined, stop_defined;
            double tol, start, stop;
            int end = 0;
            if (sscanf(rest, "%d %lf %lf %d %lf%n", &tol_defined, &tol, &start, &stop_defined, &stop, &end) != 5 ||
                !at_end(rest + end)) {
                fprintf(stderr, "setup: five numbers expected\n");
                failed = 1;
            } else {
                failed = refused("fmi2SetupExperiment", api.setup(c, tol_defined ? fmi2True : fmi2False, tol, start,
                                                                   stop_defined ? fmi2True : fmi2False, stop));
            }
        } else if (!at_end(rest) && (strcmp(word, "enter") == 0 || strcmp(word, "exit") == 0 ||
                                     strcmp(word, "terminate") == 0)) {
            fprintf(stderr, "%s: takes no argument\n", word);
            failed = 1;
        } else if (strcmp(word, "enter") == 0) {
            failed = refused("fmi2EnterInitializationMode", api.enter(c));
        } else if (strcmp(word, "exit") == 0) {
            failed = refused("fmi2ExitInitializationMode", api.exit_init(c));
        } else if (strcmp(word, "terminate") == 0) {
            failed = refused("fmi2Terminate", api.terminate(c));
        } else if (strcmp(word, "step") == 0) {
            double t, h;
            int end = 0;
            if (sscanf(rest, "%lf %lf%n", &t, &h, &end) != 2 || !at_end(rest + end)) {
                fprintf(stderr, "step: two numbers expected\n");
                failed = 1;
            } else {
                failed = refused("fmi2DoStep", api.do_step(c, t, h, fmi2True));
            }
        } else if (strcmp(word, "set") == 0 || strcmp(word, "get") == 0) {
            char *end;
            int set = word[0] == 's';
            n = strtoul(rest, &end, 10);
            if (end == rest || !read_values(&end, n, vr, set ? value : NULL) || !at_end(end)) {
                fprintf(stderr, "%s: %s\n", word, n > MAX_VALUES ? "too many values"
                                                 : "a count, then exactly that many value references (and values)");
                failed = 1;
            } else if (set) {
                failed = refused("fmi2SetReal", api.set_real(c, vr, n, value));
            } else if (!(failed = refused("fmi2GetReal", api.get_real(c, vr, n, value)))) {
                for (i = 0; i < n; i++)
                    printf(i ? " %.17g" : "%.17g", value[i]);
                printf("\n");
            }
        } else {
            fprintf(stderr, "unknown call %s\n", word);
            failed = 1;
        }
    }
    fclose(script);
    if (c != NULL)
        api.free_instance(c);
    printf("#\n");
    return failed;
}

int main(int argc, char **argv)
{
    int i;
    if (argc < 2) {
        fprintf(stderr, "usage: call_replay SCRIPT...\n");
        return 2;
    }
    for (i = 1; i < argc; i++)
        if (run_script(argv[i]))
            return 1;
    return 0;
}
