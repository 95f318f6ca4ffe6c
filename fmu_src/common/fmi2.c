/* fmi2.c: one strict FMI 2.0 co-simulation layer over any model's C equations.
 *
 * The native twin of fmu_src/common/slave.py (the generic pythonfmu slave) with
 * guard.c (the C front that polices the pythonfmu binary): the same value
 * checks with the same messages, the same state machine (fmi2_states.h), the
 * same order of work in every call, so that a native FMU and its pythonfmu
 * sibling answer every call alike.  The model comes in through fmi2_model.h
 * (its equations, model.c) and model_vars.h (its variable table, generated
 * from the ModelDef by codegen.py).
 *
 * No global state: everything lives in the instance, so a process may hold
 * any number of instances, and an FMU state is a plain copy of one.
 */
#define ADXL_MODEL_TABLES
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmi2_model.h"
#include "fmi2_states.h"
#include "fmi_front.h"
#include "model_vars.h"

/* The slave's own mode, as slave.py keeps it (it does not follow the FMI error
 * state: after a refused doStep the slave is still in step mode). */
enum { MODE_INSTANTIATED, MODE_INIT, MODE_STEP, MODE_TERMINATED };

/* Everything an FMU state holds besides the model: the slave's fields. */
typedef struct {
    int state; /* FMI state, ST_* */
    int mode;  /* MODE_* */
    int dirty; /* parameters changed since the model was configured */
    int stale; /* inputs changed since the outputs were computed */
    double time;
    double vals[MODEL_N_VARS];
} Core;

/* Where the model's bytes start after a header, aligned for any scalar. */
#define MODEL_OFFSET(T) ((sizeof(T) + 15u) & ~(size_t)15u)

typedef struct {
    fmi2CallbackFunctions cb;
    fmi2Boolean logging_on;
    char *name;
    Core core;
    Model *model; /* MODEL_OFFSET(Instance) bytes after the instance, model_size() long */
} Instance;

typedef struct {
    uint64_t magic;
    Core core;
} Saved; /* followed by the model's bytes */

static const uint64_t SAVED_MAGIC = UINT64_C(0x31544e5354584441); /* "ADXSTNT1" */
#define SERIAL_MAGIC "ADXLNATIVESTATE1"

static Model *saved_model(Saved *s) { return (Model *)((char *)s + MODEL_OFFSET(Saved)); }
static size_t saved_size(void) { return MODEL_OFFSET(Saved) + model_size(); }

/* ---- Python's repr() of a double ------------------------------------------ */
const char *adxl_repr(double x, char *out)
{
    char buf[40], digits[24];
    int prec, nd = 0, neg = 0, exp10, decpt;
    const char *p;
    char *o = out;
    if (isnan(x))
        return strcpy(out, "nan");
    if (isinf(x))
        return strcpy(out, x > 0 ? "inf" : "-inf");
    if (x == 0.0)
        return strcpy(out, signbit(x) ? "-0.0" : "0.0");
    /* the fewest significant digits that read back as x (what repr prints) */
    for (prec = 0; prec < 17; prec++) {
        snprintf(buf, sizeof buf, "%.*e", prec, x);
        if (strtod(buf, NULL) == x)
            break;
    }
    p = buf;
    if (*p == '-') {
        neg = 1;
        p++;
    }
    for (; *p && *p != 'e'; p++)
        if (*p != '.')
            digits[nd++] = *p;
    exp10 = atoi(p + 1);
    while (nd > 1 && digits[nd - 1] == '0')
        nd--;
    digits[nd] = 0;
    decpt = exp10 + 1;
    if (neg)
        *o++ = '-';
    if (decpt <= -4 || decpt > 16) { /* 1e-05, 1.5e+16 */
        *o++ = digits[0];
        if (nd > 1) {
            *o++ = '.';
            memcpy(o, digits + 1, (size_t)nd - 1);
            o += nd - 1;
        }
        sprintf(o, "e%+03d", exp10);
    } else if (decpt <= 0) { /* 0.000123 */
        *o++ = '0';
        *o++ = '.';
        for (int i = 0; i < -decpt; i++)
            *o++ = '0';
        strcpy(o, digits);
    } else if (decpt >= nd) { /* 1200.0 */
        memcpy(o, digits, (size_t)nd);
        o += nd;
        for (int i = 0; i < decpt - nd; i++)
            *o++ = '0';
        strcpy(o, ".0");
    } else { /* 12.5 */
        memcpy(o, digits, (size_t)decpt);
        o += decpt;
        *o++ = '.';
        strcpy(o, digits + decpt);
    }
    return out;
}

/* repr() of a stored value as Python holds it: float, int or bool. */
static const char *value_repr(int vr, double x, char *out)
{
    switch (MODEL_VARS[vr].type) {
    case ADXL_INTEGER:
        snprintf(out, 32, "%lld", (long long)x);
        return out;
    case ADXL_BOOLEAN:
        return strcpy(out, x != 0.0 ? "True" : "False");
    default:
        return adxl_repr(x, out);
    }
}

/* ---- logging --------------------------------------------------------------- */
static void vlog(Instance *c, fmi2Status status, const char *category, const char *fmt, va_list ap)
{
    char msg[2048], escaped[4096];
    if (!c->cb.logger)
        return;
    if (!c->logging_on && status < fmi2Error)
        return;
    vsnprintf(msg, sizeof msg, fmt, ap);
    c->cb.logger(c->cb.componentEnvironment, c->name, status, category,
                 adxl_escape_percent(msg, escaped, sizeof escaped));
}

/* An error of the FMI layer (guard.c's wording): the instance enters the error state. */
static fmi2Status fail(Instance *c, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog(c, fmi2Error, "logStatusError", fmt, ap);
    va_end(ap);
    c->core.state = ST_ERROR;
    return fmi2Error;
}

/* An error of the model (slave.py's _error): "<Model> '<instance>': <msg>". */
static fmi2Status model_fail(Instance *c, const char *fmt, ...)
{
    char msg[1800];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return fail(c, "%s '%s': %s", MODEL_NAME, c->name, msg);
}

/* A call in a state the FMI 2.0 state machine does not allow: refused, state unchanged. */
static fmi2Status refuse(Instance *c, const char *fn)
{
    if (c->cb.logger) {
        char text[200];
        snprintf(text, sizeof text, "%s is not allowed in state %s", fn, adxl_state_name(c->core.state));
        c->cb.logger(c->cb.componentEnvironment, c->name, fmi2Error, "logStatusError", text);
    }
    return fmi2Error;
}

#define ENTER(fn, mask)                        \
    Instance *c = (Instance *)component;       \
    if (!c)                                    \
        return fmi2Error;                      \
    if (c->core.state == ST_FATAL)             \
        return fmi2Fatal;                      \
    if (!(c->core.state & (mask)))             \
        return refuse(c, #fn)

#define CHECK_ARRAY(fn, ptr, n)                                        \
    {                                                                  \
        char why_[128];                                                \
        if (adxl_null_array(#fn, (ptr), (size_t)(n), why_, sizeof why_)) \
            return fail(c, "%s", why_);                                \
    }

/* ---- Var.check() ----------------------------------------------------------- */
/* 0 if x is valid for variable vr, else 1 and why (slave.py's words). */
static int check_value(int vr, double x, char *why, size_t n)
{
    const AdxlVar *v = &MODEL_VARS[vr];
    char r[32];
    if (v->type == ADXL_BOOLEAN)
        return 0;
    if (v->type == ADXL_REAL && !isfinite(x)) {
        snprintf(why, n, "%s = %s is not finite (valid: %s)", v->name, value_repr(vr, x, r), v->range);
        return 1;
    }
    if ((v->has_min && (v->min_exclusive ? x <= v->min : x < v->min)) || (v->has_max && x > v->max)) {
        snprintf(why, n, "%s = %s is out of range (valid: %s)", v->name, value_repr(vr, x, r), v->range);
        return 1;
    }
    return 0;
}

/* The first invalid value among the listed variables (slave.py's _validate). */
static int validate(const Instance *c, const int *vrs, int count, char *why, size_t n)
{
    for (int i = 0; i < count; i++)
        if (check_value(vrs[i], c->core.vals[vrs[i]], why, n))
            return 1;
    return 0;
}

static const char *type_name(int type) { return type == ADXL_REAL ? "Real" : type == ADXL_INTEGER ? "Integer" : "Boolean"; }

/* "[39 (bandwidth_x is Real), 4294967295 (no such variable)]": the value
 * references that are not of the given type, and why (slave.py's list). */
static int wrong_type(const fmi2ValueReference vr[], size_t nvr, int type, char *out, size_t n)
{
    int bad = 0;
    size_t len = 0;
    out[0] = 0;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] < MODEL_N_VARS && MODEL_VARS[vr[i]].type == type)
            continue;
        if (len + 96 < n) {
            if (vr[i] < MODEL_N_VARS)
                len += (size_t)snprintf(out + len, n - len, "%s%u (%s is %s)", bad ? ", " : "[", (unsigned)vr[i],
                                        MODEL_VARS[vr[i]].name, type_name(MODEL_VARS[vr[i]].type));
            else
                len += (size_t)snprintf(out + len, n - len, "%s%u (no such variable)", bad ? ", " : "[", (unsigned)vr[i]);
        }
        bad++;
    }
    if (bad && len + 2 < n)
        strcpy(out + len, "]");
    return bad;
}

static void reset_core(Instance *c)
{
    memset(&c->core, 0, sizeof c->core);
    for (int i = 0; i < MODEL_N_VARS; i++)
        c->core.vals[i] = MODEL_VARS[i].start;
    c->core.state = ST_INSTANTIATED;
    c->core.mode = MODE_INSTANTIATED;
    c->core.dirty = 1;
    c->core.stale = 1;
    memset(c->model, 0, model_size());
}

/* ---- the FMI 2.0 API ------------------------------------------------------ */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    Instance *c;
    const char *name = instanceName ? instanceName : "";
    (void)fmuResourceLocation, (void)visible;
    if (!functions || !functions->logger)
        return NULL;
    if (fmuType != fmi2CoSimulation) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "this FMU supports co-simulation only (fmuType must be fmi2CoSimulation)");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "fmi2Instantiate: the GUID given is not this FMU's " MODEL_GUID
                          " (a modelDescription.xml of another build?)");
        return NULL;
    }
    c = (Instance *)calloc(1, MODEL_OFFSET(Instance) + model_size());
    if (!c)
        return NULL;
    c->name = (char *)malloc(strlen(name) + 1);
    if (!c->name) {
        free(c);
        return NULL;
    }
    strcpy(c->name, name);
    c->cb = *functions;
    c->logging_on = loggingOn;
    c->model = (Model *)((char *)c + MODEL_OFFSET(Instance));
    reset_core(c);
    return c;
}

void fmi2FreeInstance(fmi2Component component)
{
    Instance *c = (Instance *)component;
    if (!c)
        return;
    free(c->name);
    free(c);
}

fmi2Status fmi2SetDebugLogging(fmi2Component component, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    ENTER(fmi2SetDebugLogging, MASK_fmi2SetDebugLogging);
    CHECK_ARRAY(fmi2SetDebugLogging, categories, nCategories);
    char why[512];
    if (adxl_bad_categories("fmi2SetDebugLogging", categories, nCategories, MODEL_LOG_CATEGORIES,
                            MODEL_N_LOG_CATEGORIES, why, sizeof why))
        return fail(c, "%s", why);
    c->logging_on = loggingOn;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component component, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    ENTER(fmi2SetupExperiment, MASK_fmi2SetupExperiment);
    (void)toleranceDefined, (void)tolerance;
    char why[256];
    if (adxl_bad_experiment("fmi2SetupExperiment", startTime, stopTimeDefined, stopTime, why, sizeof why))
        return fail(c, "%s", why);
    c->core.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component component)
{
    ENTER(fmi2EnterInitializationMode, MASK_fmi2EnterInitializationMode);
    c->core.mode = MODE_INIT;
    c->core.state = ST_INIT;
    return fmi2OK;
}

/* Validate, configure, seed and initialise the model from the present values
 * (slave.py's _initialise): deterministic, so the initial outputs read in
 * initialization mode are the ones exitInitializationMode starts from. */
static fmi2Status initialise(Instance *c, const char *refusal)
{
    char why[1024];
    double *v = c->core.vals;
    if (validate(c, MODEL_PARAMETERS, MODEL_N_PARAMETERS, why, sizeof why) ||
        validate(c, MODEL_INPUTS, MODEL_N_INPUTS, why, sizeof why))
        return model_fail(c, "%s: %s", refusal, why);
    model_configure(c->model, v);
    if (model_check_inputs(c->model, v, why, sizeof why))
        return model_fail(c, "%s: %s", refusal, why);
#if MODEL_HAS_SEED
    model_seed(c->model, (uint64_t)v[MODEL_VR_SEED]);
#endif
    model_initialize(c->model, c->core.time, v);
    c->core.stale = 0;
    c->core.dirty = 0;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component component)
{
    ENTER(fmi2ExitInitializationMode, MASK_fmi2ExitInitializationMode);
    if (initialise(c, "initialisation refused") != fmi2OK)
        return fmi2Error;
    c->core.mode = MODE_STEP;
    c->core.state = ST_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component component)
{
    ENTER(fmi2Terminate, MASK_fmi2Terminate);
    c->core.mode = MODE_TERMINATED;
    c->core.state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component component)
{
    ENTER(fmi2Reset, MASK_fmi2Reset);
    reset_core(c); /* as pythonfmu does: a fresh slave with the start values */
    return fmi2OK;
}

/* ---- get ------------------------------------------------------------------ */
static fmi2Status get_values(Instance *c, int type, const fmi2ValueReference vr[], size_t nvr)
{
    char bad[512];
    int in_error = c->core.state == ST_ERROR; /* reading is allowed there; leave the error state alone */
    if (wrong_type(vr, nvr, type, bad, sizeof bad)) {
        int state = c->core.state;
        model_fail(c, "get%s: value references %s are not %s variables of this model", type_name(type), bad,
                   type_name(type));
        if (in_error)
            c->core.state = state;
        return fmi2Error;
    }
    if (c->core.stale && c->core.mode == MODE_INIT) /* the initial outputs (initial="calculated") */
        return initialise(c, "the initial outputs cannot be computed");
    if (c->core.stale && c->core.mode == MODE_STEP) {
        if (c->core.dirty) {
            char why[1024];
            if (validate(c, MODEL_PARAMETERS, MODEL_N_PARAMETERS, why, sizeof why))
                return model_fail(c, "outputs not updated: %s", why);
            model_configure(c->model, c->core.vals);
            c->core.dirty = 0;
        }
        model_outputs(c->model, c->core.time, c->core.vals);
        c->core.stale = 0;
    }
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    ENTER(fmi2GetReal, MASK_fmi2Get);
    CHECK_ARRAY(fmi2GetReal, vr, nvr);
    CHECK_ARRAY(fmi2GetReal, value, nvr);
    fmi2Status s = get_values(c, ADXL_REAL, vr, nvr);
    for (size_t i = 0; i < nvr; i++)
        value[i] = s == fmi2OK ? c->core.vals[vr[i]] : 0.0;
    return s;
}

fmi2Status fmi2GetInteger(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    ENTER(fmi2GetInteger, MASK_fmi2Get);
    CHECK_ARRAY(fmi2GetInteger, vr, nvr);
    CHECK_ARRAY(fmi2GetInteger, value, nvr);
    fmi2Status s = get_values(c, ADXL_INTEGER, vr, nvr);
    for (size_t i = 0; i < nvr; i++)
        value[i] = s == fmi2OK ? (fmi2Integer)c->core.vals[vr[i]] : 0;
    return s;
}

fmi2Status fmi2GetBoolean(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    ENTER(fmi2GetBoolean, MASK_fmi2Get);
    CHECK_ARRAY(fmi2GetBoolean, vr, nvr);
    CHECK_ARRAY(fmi2GetBoolean, value, nvr);
    fmi2Status s = get_values(c, ADXL_BOOLEAN, vr, nvr);
    for (size_t i = 0; i < nvr; i++)
        value[i] = s == fmi2OK && c->core.vals[vr[i]] != 0.0 ? fmi2True : fmi2False;
    return s;
}

/* "[0, 1]": a value reference list as Python prints it. */
static void vr_list(const fmi2ValueReference vr[], size_t nvr, char *out, size_t n)
{
    size_t len = (size_t)snprintf(out, n, "[");
    for (size_t i = 0; i < nvr && len + 16 < n; i++)
        len += (size_t)snprintf(out + len, n - len, "%s%u", i ? ", " : "", (unsigned)vr[i]);
    snprintf(out + len, n - len, "]");
}

fmi2Status fmi2GetString(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    char list[512];
    ENTER(fmi2GetString, MASK_fmi2Get);
    CHECK_ARRAY(fmi2GetString, vr, nvr);
    CHECK_ARRAY(fmi2GetString, value, nvr);
    for (size_t i = 0; i < nvr; i++)
        value[i] = "";
    if (nvr == 0)
        return fmi2OK;
    int state = c->core.state;
    vr_list(vr, nvr, list, sizeof list);
    model_fail(c, "getString: this model has no String variables (asked for %s)", list);
    if (state == ST_ERROR)
        c->core.state = state;
    return fmi2Error;
}

/* ---- set (slave.py's _set, call for call) ------------------------------------ */
/* Value i of a set call as the double the slave stores (Python's float(), int(), bool()). */
static double value_at(const void *values, int type, size_t i)
{
    switch (type) {
    case ADXL_INTEGER:
        return (double)((const fmi2Integer *)values)[i];
    case ADXL_BOOLEAN:
        return ((const fmi2Boolean *)values)[i] ? 1.0 : 0.0;
    default:
        return ((const fmi2Real *)values)[i];
    }
}

static fmi2Status set_values(Instance *c, int type, const fmi2ValueReference vr[], size_t nvr, const void *x)
{
    char bad[512], why[1024], r1[32], r2[32];
    double *vals = c->core.vals;
    int fast = 1;
    for (size_t i = 0; i < nvr && fast; i++)
        fast = vr[i] < MODEL_N_VARS && MODEL_VARS[vr[i]].causality == ADXL_INPUT && MODEL_VARS[vr[i]].type == type;
    if (fast) { /* the hot path: inputs every step, checked at doStep */
        for (size_t i = 0; i < nvr; i++)
            vals[vr[i]] = value_at(x, type, i);
        c->core.stale = 1;
        return fmi2OK;
    }
    if (wrong_type(vr, nvr, type, bad, sizeof bad))
        return model_fail(c, "set%s: value references %s are not %s variables of this model", type_name(type), bad,
                          type_name(type));
    for (size_t i = 0; i < nvr; i++) {
        const AdxlVar *v = &MODEL_VARS[vr[i]];
        if (v->causality == ADXL_OUTPUT)
            return model_fail(c, "%s is an output and cannot be set", v->name);
        if (v->causality == ADXL_PARAMETER && (c->core.mode == MODE_STEP || c->core.mode == MODE_TERMINATED)) {
            if (!v->tunable)
                return model_fail(c,
                                  "%s is a fixed parameter: it can only be set before initialisation ends "
                                  "(refused %s, keeps %s)",
                                  v->name, value_repr((int)vr[i], value_at(x, type, i), r1), value_repr((int)vr[i], vals[vr[i]], r2));
            if (check_value((int)vr[i], value_at(x, type, i), why, sizeof why))
                return model_fail(c, "%s; keeps %s", why, value_repr((int)vr[i], vals[vr[i]], r2));
        }
    }
    for (size_t i = 0; i < nvr; i++) {
        if (MODEL_VARS[vr[i]].causality == ADXL_PARAMETER)
            c->core.dirty = 1;
        vals[vr[i]] = value_at(x, type, i);
    }
    c->core.stale = 1;
    return fmi2OK;
}

#define SETTER(fn, T, TYPE)                                                                         \
    fmi2Status fn(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, const T value[]) \
    {                                                                                               \
        ENTER(fn, MASK_fmi2Set);                                                                    \
        CHECK_ARRAY(fn, vr, nvr);                                                                   \
        CHECK_ARRAY(fn, value, nvr);                                                                \
        return set_values(c, TYPE, vr, nvr, value);                                                 \
    }
SETTER(fmi2SetReal, fmi2Real, ADXL_REAL)
SETTER(fmi2SetInteger, fmi2Integer, ADXL_INTEGER)
SETTER(fmi2SetBoolean, fmi2Boolean, ADXL_BOOLEAN)

fmi2Status fmi2SetString(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    char list[512];
    ENTER(fmi2SetString, MASK_fmi2Set);
    CHECK_ARRAY(fmi2SetString, vr, nvr);
    CHECK_ARRAY(fmi2SetString, value, nvr);
    if (nvr == 0)
        return fmi2OK;
    vr_list(vr, nvr, list, sizeof list);
    return model_fail(c, "setString: this model has no String variables (value references %s)", list);
}

/* ---- step ------------------------------------------------------------------- */
fmi2Status fmi2DoStep(fmi2Component component, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    char why[1024];
    double *v;
    ENTER(fmi2DoStep, MASK_fmi2DoStep);
    (void)noSetFMUStatePriorToCurrentPoint;
    v = c->core.vals;
    if (adxl_bad_step("fmi2DoStep", currentCommunicationPoint, communicationStepSize, why, sizeof why))
        return fail(c, "%s", why);
    if (c->core.dirty) {
        if (validate(c, MODEL_PARAMETERS, MODEL_N_PARAMETERS, why, sizeof why))
            return model_fail(c, "doStep refused: %s", why);
        model_configure(c->model, v);
        c->core.dirty = 0;
    }
    if (!model_inputs_ok(c->model, v) && validate(c, MODEL_INPUTS, MODEL_N_INPUTS, why, sizeof why))
        return model_fail(c, "doStep refused at this step: %s", why); /* the fast test decides nothing alone */
    if (model_check_inputs(c->model, v, why, sizeof why))
        return model_fail(c, "doStep refused at this step: %s", why);
    model_step(c->model, currentCommunicationPoint, communicationStepSize, v);
    c->core.stale = 0;
    c->core.time = currentCommunicationPoint + communicationStepSize;
    return fmi2OK;
}

/* ---- FMU states -------------------------------------------------------------- */
fmi2Status fmi2GetFMUstate(fmi2Component component, fmi2FMUstate *FMUstate)
{
    Saved *s;
    ENTER(fmi2GetFMUstate, MASK_fmi2FMUstate);
    CHECK_ARRAY(fmi2GetFMUstate, FMUstate, 1);
    s = (Saved *)*FMUstate; /* a state given back is overwritten in place (FMI 2.0, 2.1.8) */
    if (s && s->magic != SAVED_MAGIC)
        return fail(c, "fmi2GetFMUstate: the state given to overwrite is not one of this FMU");
    if (!s && !(s = (Saved *)calloc(1, saved_size())))
        return fail(c, "fmi2GetFMUstate: out of memory");
    s->magic = SAVED_MAGIC;
    s->core = c->core;
    memcpy(saved_model(s), c->model, model_size());
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component component, fmi2FMUstate FMUstate)
{
    Saved *s = (Saved *)FMUstate;
    ENTER(fmi2SetFMUstate, MASK_fmi2FMUstate);
    if (!s || s->magic != SAVED_MAGIC)
        return fail(c, "fmi2SetFMUstate: no state of this FMU given");
    if (s->core.state == ST_ERROR || s->core.state == ST_FATAL)
        return fail(c, "fmi2SetFMUstate: that state was saved in an error state");
    c->core = s->core;
    memcpy(c->model, saved_model(s), model_size());
    /* as slave.py's _restore: the model configured from the restored values */
    model_configure(c->model, c->core.vals);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component component, fmi2FMUstate *FMUstate)
{
    ENTER(fmi2FreeFMUstate, MASK_fmi2FMUstate);
    if (!FMUstate || !*FMUstate)
        return fmi2OK;
    ((Saved *)*FMUstate)->magic = 0;
    free(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

/* Serialized: a magic text, the GUID (a state of another model or build is
 * refused), the payload length and its checksum, then the saved state's bytes. */
typedef struct {
    char magic[16];
    char guid[40];
    uint64_t payload;
    uint64_t checksum; /* FNV-1a of the payload: damaged bytes are refused */
} SerialHead;

static uint64_t fnv1a(const void *data, size_t n)
{
    const unsigned char *p = (const unsigned char *)data;
    uint64_t h = UINT64_C(0xcbf29ce484222325);
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= UINT64_C(0x100000001b3);
    }
    return h;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component component, fmi2FMUstate FMUstate, size_t *size)
{
    Saved *s = (Saved *)FMUstate;
    ENTER(fmi2SerializedFMUstateSize, MASK_fmi2FMUstate);
    CHECK_ARRAY(fmi2SerializedFMUstateSize, size, 1);
    if (!s || s->magic != SAVED_MAGIC)
        return fail(c, "fmi2SerializedFMUstateSize: no state of this FMU given");
    *size = sizeof(SerialHead) + saved_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component component, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    Saved *s = (Saved *)FMUstate;
    SerialHead head;
    ENTER(fmi2SerializeFMUstate, MASK_fmi2FMUstate);
    if (!s || s->magic != SAVED_MAGIC)
        return fail(c, "fmi2SerializeFMUstate: no state of this FMU given");
    if (!serializedState || size != sizeof head + saved_size())
        return fail(c, "fmi2SerializeFMUstate: a buffer of %zu bytes given, %zu needed", serializedState ? size : 0,
                    sizeof head + saved_size());
    memset(&head, 0, sizeof head);
    memcpy(head.magic, SERIAL_MAGIC, sizeof head.magic);
    snprintf(head.guid, sizeof head.guid, "%s", MODEL_GUID);
    head.payload = saved_size();
    head.checksum = fnv1a(s, saved_size());
    memcpy(serializedState, &head, sizeof head);
    memcpy(serializedState + sizeof head, s, saved_size());
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component component, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    SerialHead head;
    Saved *s;
    ENTER(fmi2DeSerializeFMUstate, MASK_fmi2FMUstate);
    CHECK_ARRAY(fmi2DeSerializeFMUstate, FMUstate, 1);
    if (!serializedState || size < sizeof head)
        return fail(c, "fmi2DeSerializeFMUstate: %zu bytes is not a state of this FMU", serializedState ? size : 0);
    memcpy(&head, serializedState, sizeof head);
    if (memcmp(head.magic, SERIAL_MAGIC, sizeof head.magic) != 0)
        return fail(c, "fmi2DeSerializeFMUstate: not a serialized state of a native adxl-fmu FMU");
    if (strncmp(head.guid, MODEL_GUID, sizeof head.guid) != 0)
        return fail(c, "fmi2DeSerializeFMUstate: the state is of another FMU (GUID %.39s, this one is %s)", head.guid,
                    MODEL_GUID);
    if (head.payload != saved_size() || size != sizeof head + saved_size())
        return fail(c, "fmi2DeSerializeFMUstate: %zu bytes, a state of this FMU has %zu", size,
                    sizeof head + saved_size());
    s = (Saved *)calloc(1, saved_size());
    if (!s)
        return fail(c, "fmi2DeSerializeFMUstate: out of memory");
    memcpy(s, serializedState + sizeof head, saved_size());
    if (fnv1a(s, saved_size()) != head.checksum || s->magic != SAVED_MAGIC ||
        !(s->core.state & (ST_INSTANTIATED | ST_INIT | ST_STEP | ST_TERMINATED)) || s->core.mode < MODE_INSTANTIATED ||
        s->core.mode > MODE_TERMINATED) {
        free(s);
        return fail(c, "fmi2DeSerializeFMUstate: the bytes do not hold a valid state (damaged or not of this FMU)");
    }
    for (int i = 0; i < MODEL_N_PARAMETERS; i++) {
        char why[512];
        if (check_value(MODEL_PARAMETERS[i], s->core.vals[MODEL_PARAMETERS[i]], why, sizeof why)) {
            free(s);
            return fail(c, "fmi2DeSerializeFMUstate: the state's %s", why);
        }
    }
    if (*FMUstate)
        fmi2FreeFMUstate(component, FMUstate);
    *FMUstate = s;
    return fmi2OK;
}

/* ---- what this FMU does not provide (fmi_front.h) ---------------------------- */
#define ADXL_STUB_ENTER(fn, mask) ENTER(fn, mask)
#define ADXL_STUB_REFUSE(fn) return fail(c, "%s", ADXL_WHY_##fn)
ADXL_FMI2_STUBS

fmi2Status fmi2GetRealStatus(fmi2Component component, const fmi2StatusKind s, fmi2Real *value)
{
    ENTER(fmi2GetRealStatus, MASK_fmi2Status);
    CHECK_ARRAY(fmi2GetRealStatus, value, 1);
    if (s != fmi2LastSuccessfulTime)
        return fail(c, "fmi2GetRealStatus: only fmi2LastSuccessfulTime is provided");
    *value = c->core.time;
    return fmi2OK;
}
