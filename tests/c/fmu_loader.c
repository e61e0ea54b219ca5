#ifndef _WIN32
#define _XOPEN_SOURCE 700   /* realpath */
#endif
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
#else
#include <dlfcn.h>
#endif

#include "fmu_loader.h"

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

static void close_library(void *library)
{
#ifdef _WIN32
    FreeLibrary((HMODULE)library);
#else
    dlclose(library);
#endif
}

static const char *load_error(void)
{
#ifdef _WIN32
    static char message[64];
    snprintf(message, sizeof message, "Windows error %lu", (unsigned long)GetLastError());
    return message;
#else
    return dlerror();
#endif
}

/* The absolute path of `dir`, with '/' separators (Windows: "C:/x/y"). 0 on failure. */
static int absolute(const char *dir, char *out, size_t size)
{
#ifdef _WIN32
    DWORD n = GetFullPathNameA(dir, (DWORD)size, out, NULL);
    if (n == 0 || n >= size) return 0;
    for (char *c = out; *c; c++)
        if (*c == '\\') *c = '/';
    return 1;
#else
    char *real = realpath(dir, NULL);
    if (!real || strlen(real) >= size) {
        free(real);
        return 0;
    }
    strcpy(out, real);
    free(real);
    return 1;
#endif
}

/* file:// + (Windows: '/' before the drive) + the path, every byte outside RFC 3986's
   unreserved set and '/' and ':' percent-encoded, + /resources. */
static int resource_uri(const char *path, char *uri, size_t size)
{
    static const char hex[] = "0123456789ABCDEF";
    size_t k = (size_t)snprintf(uri, size, "file://%s", path[0] == '/' ? "" : "/");
    for (const unsigned char *c = (const unsigned char *)path; *c; c++) {
        if (k + 4 >= size) return 0;
        if ((*c >= 'A' && *c <= 'Z') || (*c >= 'a' && *c <= 'z') || (*c >= '0' && *c <= '9') ||
            strchr("-._~/:", *c)) {
            uri[k++] = (char)*c;
        } else {
            uri[k++] = '%';
            uri[k++] = hex[*c >> 4];
            uri[k++] = hex[*c & 15];
        }
    }
    return snprintf(uri + k, size - k, "/resources") < (int)(size - k);
}

/* A function's address from the library as data into the table's function pointer (same size
   on every platform here), without the cast ISO C forbids. */
#define FMU_LOOKUP(p, f)                                                  \
    sym = symbol(fmu->library, "fmi2" #f);                                \
    if (!sym) {                                                           \
        fprintf(stderr, "%s: fmi2" #f " not found\n", path);              \
        missing = 1;                                                      \
    }                                                                     \
    memcpy(&fmu->api.f, &sym, sizeof sym);

int fmu_load(const char *unzipped_dir, const char *identifier, LoadedFmu *fmu)
{
    char dir[4096], path[4200];
    memset(fmu, 0, sizeof *fmu);
    if (!absolute(unzipped_dir, dir, sizeof dir) ||
        !resource_uri(dir, fmu->resource_uri, sizeof fmu->resource_uri)) {
        fprintf(stderr, "%s: no absolute path or URI for it\n", unzipped_dir);
        return 1;
    }
    snprintf(path, sizeof path, "%s/binaries/%s/%s%s", dir, FMU_PLATFORM, identifier, FMU_SUFFIX);
    fmu->library = open_library(path);
    if (!fmu->library) {
        fprintf(stderr, "%s: %s\n", path, load_error());
        return 1;
    }
    void *sym;
    int missing = 0;
    fmu->api.id = identifier;
    FMU_FUNCTIONS(FMU_LOOKUP, )
    if (missing) {
        fmu_unload(fmu);
        return 1;
    }
    return 0;
}

void fmu_unload(LoadedFmu *fmu)
{
    if (fmu->library) close_library(fmu->library);
    fmu->library = NULL;
}
