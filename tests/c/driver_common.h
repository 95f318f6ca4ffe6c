/* driver_common.h: what the FMI 2.0 driver (driver.c) and the FMI 3.0 driver (driver3.c) share:
 * loading a library on Linux and Windows, fatal errors, reading a file, and one attribute of an
 * XML tag.  The includer defines DRIVER_NAME (the prefix of its fatal messages) and its own
 * PLATFORM_FOLDER (the binaries/ folder differs between FMI 2.0 and 3.0). */
#ifndef DRIVER_COMMON_H
#define DRIVER_COMMON_H

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- the platform: loading a library ------------------------------------------ */
#ifdef _WIN32
#include <windows.h>
#define LIBRARY_EXT ".dll"
typedef HMODULE Library;
static inline Library library_open(const char *path) { return LoadLibraryA(path); }
static inline void *library_symbol(Library lib, const char *name)
{
    FARPROC p = GetProcAddress(lib, name);
    void *v;
    memcpy(&v, &p, sizeof v);
    return v;
}
static inline void library_close(Library lib) { FreeLibrary(lib); }
static inline const char *library_error(void)
{
    static char buf[64];
    snprintf(buf, sizeof buf, "Windows error %lu", (unsigned long)GetLastError());
    return buf;
}
static inline int libpython_mapped(void)
{
    char name[32];
    if (GetModuleHandleA("python3.dll"))
        return 1;
    for (int minor = 0; minor < 40; minor++) {
        snprintf(name, sizeof name, "python3%d.dll", minor);
        if (GetModuleHandleA(name))
            return 1;
    }
    return 0;
}
#else
#include <dlfcn.h>
#define LIBRARY_EXT ".so"
typedef void *Library;
static inline Library library_open(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static inline void *library_symbol(Library lib, const char *name) { return dlsym(lib, name); }
static inline void library_close(Library lib) { dlclose(lib); }
static inline const char *library_error(void) { return dlerror(); }
static inline int libpython_mapped(void)
{
    FILE *maps = fopen("/proc/self/maps", "r");
    char line[4096];
    int found = 0;
    if (!maps)
        return -1;
    while (fgets(line, sizeof line, maps))
        found |= strstr(line, "libpython") != NULL;
    fclose(maps);
    return found;
}
#endif

/* ---- small helpers ---------------------------------------------------------------- */
static void die(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, DRIVER_NAME ": ");
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, "\n");
    va_end(ap);
    exit(2);
}

static inline char *slurp(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        die("cannot open %s", path);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = malloc((size_t)n + 1);
    if (!buf || fread(buf, 1, (size_t)n, f) != (size_t)n)
        die("cannot read %s", path);
    buf[n] = 0;
    fclose(f);
    return buf;
}

/* The value of attribute `name` in the tag that starts at `tag` (up to its '>'). */
static inline int attribute(const char *tag, const char *name, char *out, size_t n)
{
    const char *end = strchr(tag, '>');
    char key[64];
    snprintf(key, sizeof key, " %s=\"", name);
    const char *p = strstr(tag, key);
    if (!p || (end && p > end))
        return 0;
    p += strlen(key);
    const char *q = strchr(p, '"');
    size_t len = (size_t)(q - p) < n - 1 ? (size_t)(q - p) : n - 1;
    memcpy(out, p, len);
    out[len] = 0;
    return 1;
}

#endif
