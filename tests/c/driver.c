/* driver.c: runs a native FMU without Python, straight from its files.
 *
 *   driver FMU_DIR IN_CSV OUT_CSV
 *
 * FMU_DIR is an unzipped FMU (modelDescription.xml, binaries/linux64/<id>.so);
 * IN_CSV and OUT_CSV are one of the shared test vectors (tests/vectors/, format
 * in tools/make_vectors.py).  The driver loads the binary with dlopen, checks
 * that no libpython is mapped into its process, runs the vector on two
 * instances side by side, and compares every output with the expected one bit
 * for bit.  Halfway it saves the FMU state, serializes it, and at the end
 * deserializes it and runs the second half again, which must repeat exactly.
 * Exit status: 0 all equal, 1 a difference, 2 a usage, file or FMI error.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define MAX_VARS 256
#define MAX_COLS 64
#define INSTANCES 2

typedef struct {
    char name[128];
    unsigned vr;
    char type; /* 'R', 'I', 'B' */
    char causality; /* 'p', 'i', 'o', 'l' */
} Var;

static Var vars[MAX_VARS];
static int nvars;

typedef struct {
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *freeInstance;
    fmi2SetupExperimentTYPE *setupExperiment;
    fmi2EnterInitializationModeTYPE *enterInit;
    fmi2ExitInitializationModeTYPE *exitInit;
    fmi2TerminateTYPE *terminate;
    fmi2DoStepTYPE *doStep;
    fmi2GetRealTYPE *getReal;
    fmi2GetIntegerTYPE *getInteger;
    fmi2GetBooleanTYPE *getBoolean;
    fmi2SetRealTYPE *setReal;
    fmi2SetIntegerTYPE *setInteger;
    fmi2SetBooleanTYPE *setBoolean;
    fmi2GetFMUstateTYPE *getState;
    fmi2SetFMUstateTYPE *setState;
    fmi2FreeFMUstateTYPE *freeState;
    fmi2SerializedFMUstateSizeTYPE *stateSize;
    fmi2SerializeFMUstateTYPE *serialize;
    fmi2DeSerializeFMUstateTYPE *deserialize;
} Api;

static void die(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "driver: ");
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, "\n");
    va_end(ap);
    exit(2);
}

static char *slurp(const char *path)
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
static int attribute(const char *tag, const char *name, char *out, size_t n)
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

static void read_description(const char *xml, char *ident, char *guid)
{
    const char *root = strstr(xml, "<fmiModelDescription");
    const char *cs = strstr(xml, "<CoSimulation");
    if (!root || !cs || !attribute(root, "guid", guid, 128) || !attribute(cs, "modelIdentifier", ident, 128))
        die("modelDescription.xml: no guid or CoSimulation modelIdentifier");
    for (const char *p = strstr(xml, "<ScalarVariable"); p; p = strstr(p + 1, "<ScalarVariable")) {
        Var *v = &vars[nvars];
        char vr[32], caus[32] = "local";
        if (nvars == MAX_VARS)
            die("more than %d variables", MAX_VARS);
        if (!attribute(p, "name", v->name, sizeof v->name) || !attribute(p, "valueReference", vr, sizeof vr))
            die("a ScalarVariable without name or valueReference");
        attribute(p, "causality", caus, sizeof caus);
        v->vr = (unsigned)strtoul(vr, NULL, 10);
        v->causality = caus[0] == 'p' ? 'p' : caus[0] == 'i' ? 'i' : caus[0] == 'o' ? 'o' : 'l';
        const char *body = strchr(p, '>') + 1;
        while (*body == ' ' || *body == '\n' || *body == '\r' || *body == '\t')
            body++;
        v->type = strncmp(body, "<Real", 5) == 0 ? 'R' : strncmp(body, "<Integer", 8) == 0 ? 'I'
                : strncmp(body, "<Boolean", 8) == 0 ? 'B' : '?';
        if (v->type == '?')
            die("%s: only Real, Integer and Boolean variables are supported", v->name);
        nvars++;
    }
}

static Var *find(const char *name)
{
    for (int i = 0; i < nvars; i++)
        if (strcmp(vars[i].name, name) == 0)
            return &vars[i];
    die("the FMU has no variable %s", name);
    return NULL;
}

/* ---- the vector ------------------------------------------------------------- */
typedef struct {
    Var *var[MAX_COLS];
    int n;
} Columns;

typedef struct {
    Columns start, cols, outs;
    double start_values[MAX_COLS];
    double *rows;     /* nrows x (2 + cols.n): time, h, values */
    double *expected; /* (nrows + 1) x (1 + outs.n): time, outputs */
    int nrows;
} Vector;

static int split(char *line, char **cells, int max)
{
    int n = 0;
    for (char *tok = strtok(line, ",\r\n"); tok && n < max; tok = strtok(NULL, ",\r\n"))
        cells[n++] = tok;
    return n;
}

static void read_in(const char *path, Vector *vec)
{
    char *text = slurp(path), *save = NULL, *cells[MAX_COLS + 2];
    int header = 0, cap = 0;
    for (char *line = strtok_r(text, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        if (line[0] == '#') {
            char name[128], value[128];
            if (sscanf(line, "# start: %127s = %127s", name, value) == 2) {
                vec->start.var[vec->start.n] = find(name);
                vec->start_values[vec->start.n++] = strtod(value, NULL);
            }
            continue;
        }
        int n = split(line, cells, MAX_COLS + 2);
        if (!header) {
            if (n < 2 || strcmp(cells[0], "time") || strcmp(cells[1], "h"))
                die("%s: the header must start with time,h", path);
            for (int i = 2; i < n; i++)
                vec->cols.var[vec->cols.n++] = find(cells[i]);
            header = 1;
            continue;
        }
        if (n != 2 + vec->cols.n)
            die("%s: row %d has %d cells, the header %d", path, vec->nrows + 1, n, 2 + vec->cols.n);
        if (vec->nrows == cap) {
            cap = cap ? 2 * cap : 256;
            vec->rows = realloc(vec->rows, (size_t)cap * (size_t)n * sizeof(double));
        }
        for (int i = 0; i < n; i++)
            vec->rows[(size_t)vec->nrows * (size_t)n + (size_t)i] = strtod(cells[i], NULL);
        vec->nrows++;
    }
    free(text);
}

static void read_out(const char *path, Vector *vec)
{
    char *text = slurp(path), *save = NULL, *cells[MAX_COLS + 1];
    int row = -1, width = 0;
    for (char *line = strtok_r(text, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        int n = split(line, cells, MAX_COLS + 1);
        if (row < 0) {
            for (int i = 1; i < n; i++)
                vec->outs.var[vec->outs.n++] = find(cells[i]);
            width = n;
            vec->expected = malloc((size_t)(vec->nrows + 1) * (size_t)width * sizeof(double));
            row = 0;
            continue;
        }
        if (n != width || row > vec->nrows)
            die("%s: row %d does not fit the input vector", path, row + 1);
        for (int i = 0; i < n; i++)
            vec->expected[(size_t)row * (size_t)width + (size_t)i] = strtod(cells[i], NULL);
        row++;
    }
    if (row != vec->nrows + 1)
        die("%s: %d rows of outputs for %d steps (need steps + 1)", path, row, vec->nrows);
    free(text);
}

/* ---- FMI -------------------------------------------------------------------- */
static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    (void)env;
    fprintf(stderr, "[%s] %s (status %d): %s\n", name, category, (int)status, message);
}

static void check(fmi2Status s, const char *what)
{
    if (s != fmi2OK)
        die("%s returned status %d", what, (int)s);
}

static void set_value(const Api *f, fmi2Component c, const Var *v, double x)
{
    if (v->type == 'R') {
        fmi2Real r = x;
        check(f->setReal(c, &v->vr, 1, &r), "fmi2SetReal");
    } else if (v->type == 'I') {
        fmi2Integer i = (fmi2Integer)x;
        check(f->setInteger(c, &v->vr, 1, &i), "fmi2SetInteger");
    } else {
        fmi2Boolean b = x != 0.0;
        check(f->setBoolean(c, &v->vr, 1, &b), "fmi2SetBoolean");
    }
}

static double get_value(const Api *f, fmi2Component c, const Var *v)
{
    if (v->type == 'R') {
        fmi2Real r;
        check(f->getReal(c, &v->vr, 1, &r), "fmi2GetReal");
        return r;
    }
    if (v->type == 'I') {
        fmi2Integer i;
        check(f->getInteger(c, &v->vr, 1, &i), "fmi2GetInteger");
        return i;
    }
    fmi2Boolean b;
    check(f->getBoolean(c, &v->vr, 1, &b), "fmi2GetBoolean");
    return b ? 1.0 : 0.0;
}

static long differences;

/* Outputs after step `row` (row 0: after initialisation) against the vector, bit for bit. */
static void compare(const Api *f, fmi2Component c, const Vector *vec, int row, double t, const char *who)
{
    const double *want = vec->expected + (size_t)row * (size_t)(1 + vec->outs.n);
    if (memcmp(&t, &want[0], sizeof t) != 0) {
        if (differences++ < 10)
            fprintf(stderr, "%s row %d: time %.17g, expected %.17g\n", who, row, t, want[0]);
    }
    for (int i = 0; i < vec->outs.n; i++) {
        double got = get_value(f, c, vec->outs.var[i]);
        if (memcmp(&got, &want[1 + i], sizeof got) != 0 && differences++ < 10)
            fprintf(stderr, "%s row %d: %s = %.17g, expected %.17g\n", who, row, vec->outs.var[i]->name, got,
                    want[1 + i]);
    }
}

static void step_row(const Api *f, fmi2Component c, const Vector *vec, int k, double *t)
{
    const double *row = vec->rows + (size_t)k * (size_t)(2 + vec->cols.n);
    if (k > 0)
        for (int i = 0; i < vec->cols.n; i++)
            set_value(f, c, vec->cols.var[i], row[2 + i]);
    check(f->doStep(c, row[0], row[1], fmi2True), "fmi2DoStep");
    *t = row[0] + row[1];
}

static int libpython_mapped(void)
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

int main(int argc, char **argv)
{
    char path[4096], ident[128], guid[128];
    Vector vec;
    Api f;
    if (argc != 4)
        die("usage: driver FMU_DIR IN_CSV OUT_CSV");
    memset(&vec, 0, sizeof vec);

    snprintf(path, sizeof path, "%s/modelDescription.xml", argv[1]);
    char *xml = slurp(path);
    read_description(xml, ident, guid);
    free(xml);
    read_in(argv[2], &vec);
    read_out(argv[3], &vec);
    if (vec.nrows < 2)
        die("%s: the vector needs at least two steps", argv[2]);

    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", argv[1], ident);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib)
        die("dlopen %s: %s", path, dlerror());
#define SYM(field, name)                                       \
    *(void **)(&f.field) = dlsym(lib, name);                   \
    if (!f.field)                                              \
        die("%s does not export %s", path, name);
    SYM(instantiate, "fmi2Instantiate") SYM(freeInstance, "fmi2FreeInstance")
    SYM(setupExperiment, "fmi2SetupExperiment") SYM(enterInit, "fmi2EnterInitializationMode")
    SYM(exitInit, "fmi2ExitInitializationMode") SYM(terminate, "fmi2Terminate") SYM(doStep, "fmi2DoStep")
    SYM(getReal, "fmi2GetReal") SYM(getInteger, "fmi2GetInteger") SYM(getBoolean, "fmi2GetBoolean")
    SYM(setReal, "fmi2SetReal") SYM(setInteger, "fmi2SetInteger") SYM(setBoolean, "fmi2SetBoolean")
    SYM(getState, "fmi2GetFMUstate") SYM(setState, "fmi2SetFMUstate") SYM(freeState, "fmi2FreeFMUstate")
    SYM(stateSize, "fmi2SerializedFMUstateSize") SYM(serialize, "fmi2SerializeFMUstate")
    SYM(deserialize, "fmi2DeSerializeFMUstate")
#undef SYM

    int py = libpython_mapped();
    printf("libpython mapped into this process: %s\n", py < 0 ? "unknown" : py ? "YES" : "no");
    if (py != 0)
        die("expected a process without libpython");

    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c[INSTANCES];
    const double t0 = vec.rows[0];
    for (int n = 0; n < INSTANCES; n++) {
        char name[32];
        snprintf(name, sizeof name, "driver%d", n);
        c[n] = f.instantiate(name, fmi2CoSimulation, guid, "file:///nonexistent", &cb, fmi2False, fmi2False);
        if (!c[n])
            die("fmi2Instantiate failed");
        check(f.setupExperiment(c[n], fmi2False, 0.0, t0, fmi2False, 0.0), "fmi2SetupExperiment");
        check(f.enterInit(c[n]), "fmi2EnterInitializationMode");
        for (int i = 0; i < vec.start.n; i++)
            set_value(&f, c[n], vec.start.var[i], vec.start_values[i]);
        for (int i = 0; i < vec.cols.n; i++)
            set_value(&f, c[n], vec.cols.var[i], vec.rows[2 + i]);
        check(f.exitInit(c[n]), "fmi2ExitInitializationMode");
        compare(&f, c[n], &vec, 0, t0, name);
    }

    /* both instances side by side; a state of instance 0 saved and serialized halfway */
    const int half = vec.nrows / 2;
    fmi2FMUstate saved = NULL;
    fmi2Byte *blob = NULL;
    size_t size = 0;
    double t = t0, t_half = t0;
    for (int k = 0; k < vec.nrows; k++) {
        if (k == half) {
            check(f.getState(c[0], &saved), "fmi2GetFMUstate");
            check(f.stateSize(c[0], saved, &size), "fmi2SerializedFMUstateSize");
            blob = malloc(size);
            check(f.serialize(c[0], saved, blob, size), "fmi2SerializeFMUstate");
            check(f.freeState(c[0], &saved), "fmi2FreeFMUstate");
            t_half = t;
        }
        for (int n = 0; n < INSTANCES; n++) {
            double tn;
            step_row(&f, c[n], &vec, k, &tn);
            compare(&f, c[n], &vec, k + 1, tn, n ? "driver1" : "driver0");
            t = tn;
        }
    }
    /* the second half again, from the deserialized state */
    fmi2FMUstate restored = NULL;
    check(f.deserialize(c[0], blob, size, &restored), "fmi2DeSerializeFMUstate");
    check(f.setState(c[0], restored), "fmi2SetFMUstate");
    check(f.freeState(c[0], &restored), "fmi2FreeFMUstate");
    t = t_half;
    for (int k = half; k < vec.nrows; k++) {
        step_row(&f, c[0], &vec, k, &t);
        compare(&f, c[0], &vec, k + 1, t, "replay");
    }
    free(blob);

    for (int n = 0; n < INSTANCES; n++) {
        check(f.terminate(c[n]), "fmi2Terminate");
        f.freeInstance(c[n]);
    }
    dlclose(lib);
    printf("%s: %d steps x %d instances + %d replayed, %d outputs each: %ld differences\n", ident, vec.nrows,
           INSTANCES, vec.nrows - half, vec.outs.n, differences);
    free(vec.rows);
    free(vec.expected);
    return differences ? 1 : 0;
}
