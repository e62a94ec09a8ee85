/* FMI 2.0 wrapper of a symsusp model (model exchange and co-simulation in one binary).
 *
 * Written for symsusp; the model itself is the CasADi-generated function SF_EVAL
 *   (x, w, u, p) -> (dx/dt, outputs)
 * and everything model-specific (sizes, defaults, controller matrices, GUID) comes from
 * symsusp_fmu_config.h, which `symsusp export fmu` writes next to this file.
 *
 * Value references: states [0, NX), their derivatives [NX, 2 NX), road inputs, actuator
 * commands (absent when a controller is inside), outputs, parameters -- in that order.
 * The parameters are those the model's equations use (SF_NPV of them); SF_P_VAR maps each
 * to its place in the model function's full parameter vector (SF_NP entries, the others
 * fixed at their defaults).
 * Co-simulation integrates with the classical Runge-Kutta method (RK4) at the fixed step
 * SF_RK4_STEP (shorter last sub-step so that communication points and controller samples
 * are hit exactly).  A controller inside is the discrete state space
 *   u[k] = Ck xk[k] + Dk y(t_k),  xk[k+1] = Ak xk[k] + Bk y(t_k),  t_k = t0 + k SF_DT,
 * with u held over each sample (zero-order hold); in model exchange t_k are time events,
 * sampled in the first fmi2NewDiscreteStates at t_k.
 * In co-simulation the sample at a communication point t_k is taken at the start of the
 * step from t_k, with the inputs as set when fmi2DoStep is called (the measurements see
 * the road at t_k); so the commands read as outputs at t_k are still those of the sample
 * before.  This holds for t0 too: the first sample is taken in the first fmi2DoStep, not in
 * fmi2ExitInitializationMode, so an input set after initialization and before the first
 * step (as libcosim does) is seen, and one set in initialization mode gives the same
 * sample.  Before the first step the commands read as outputs are the controller's at rest
 * (zero).
 *
 * The calling sequence is checked against the state machines of FMI 2.0 (sections 3.2.3
 * and 4.2.4): a function called in a state where the standard does not allow it, bad
 * arguments (a communication step <= 0, a communication point other than the FMU's time,
 * an unknown or unsettable value reference) and a failure of the model function return
 * fmi2Error with a message, and leave the instance in the error state, from which only
 * the getters, fmi2SetDebugLogging, fmi2Reset and fmi2FreeInstance are allowed.
 *
 * Log categories (declared in modelDescription.xml): logStatusError (the message of every
 * fmi2Error; on by default) and logAll (every message: also each state change and each
 * controller sample; on with loggingOn).  fmi2SetDebugLogging switches the named ones, or
 * all with no names; an unknown name is an error.
 * No memory is allocated after fmi2Instantiate (which uses the environment's allocator).
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "symsusp_fmu_config.h"

#define SF_VR_X 0
#define SF_VR_DX (SF_VR_X + SF_NX)
#define SF_VR_W (SF_VR_DX + SF_NX)
#define SF_VR_U (SF_VR_W + SF_NW)
#define SF_VR_OUT (SF_VR_U + SF_NU_IN)
#define SF_VR_P (SF_VR_OUT + SF_NO)
#define SF_NVR (SF_VR_P + SF_NPV)
#define SF_MAX1(n) ((n) > 0 ? (n) : 1)
#define SF_TIME_EPS 1e-9

/* the states of the FMI 2.0 state machines (model exchange and co-simulation) */
#define SF_INSTANTIATED 1u
#define SF_INIT 2u
#define SF_EVENT 4u      /* model exchange */
#define SF_CONTINUOUS 8u /* model exchange */
#define SF_STEP 16u      /* co-simulation: stepComplete */
#define SF_TERMINATED 32u
#define SF_ERROR 64u
#define SF_ANY 127u
#define SF_AFTER_INIT (SF_INIT | SF_EVENT | SF_CONTINUOUS | SF_STEP | SF_TERMINATED | SF_ERROR)

/* log categories, bits of Instance.log (names as in modelDescription.xml) */
#define SF_LOG_ERROR 1u
#define SF_LOG_ALL 2u
static const char* const SF_CATEGORY[] = {"logStatusError", "logAll"};
#define SF_NCATEGORIES 2

typedef struct {
    fmi2CallbackFunctions functions;
    char name[128];
    fmi2Type type;
    unsigned state;
    unsigned log;
    double time, start_time;
    double x[SF_MAX1(SF_NX)];
    double w[SF_MAX1(SF_NW)];
    double u[SF_MAX1(SF_NU)];
    double p[SF_MAX1(SF_NP)];
    double xk[SF_MAX1(SF_NK)];
    long sample_index; /* the next controller sample is at start_time + sample_index SF_DT */
    double dx[SF_MAX1(SF_NX)];
    double out[SF_MAX1(SF_NO)];
    /* RK4 stages and work arrays of the CasADi function (sizes fixed at export time) */
    double k1[SF_MAX1(SF_NX)], k2[SF_MAX1(SF_NX)], k3[SF_MAX1(SF_NX)], k4[SF_MAX1(SF_NX)];
    double xs[SF_MAX1(SF_NX)];
    const casadi_real* arg[SF_MAX1(SF_SZ_ARG)];
    casadi_real* res[SF_MAX1(SF_SZ_RES)];
    casadi_int iw[SF_MAX1(SF_SZ_IW)];
    casadi_real work[SF_MAX1(SF_SZ_W)];
} Instance;

static const char* state_name(unsigned state) {
    switch (state) {
    case SF_INSTANTIATED: return "instantiated";
    case SF_INIT: return "initializationMode";
    case SF_EVENT: return "eventMode";
    case SF_CONTINUOUS: return "continuousTimeMode";
    case SF_STEP: return "stepComplete";
    case SF_TERMINATED: return "terminated";
    default: return "error";
    }
}

/* Hands `text` to the environment's logger as its format string with no arguments (a
   logger written in a language without C varargs, FMPy's for one, prints it as it is); a
   '%' in it is doubled, so a logger that does format it prints the same text. */
static void emit(const fmi2CallbackFunctions* functions, const char* name, fmi2Status status,
                 const char* category, const char* text) {
    char safe[1024];
    size_t i, j = 0;
    if (!functions || !functions->logger) return;
    for (i = 0; text[i] && j + 2 < sizeof safe; i++) {
        safe[j++] = text[i];
        if (text[i] == '%') safe[j++] = '%';
    }
    safe[j] = '\0';
    functions->logger(functions->componentEnvironment, name ? name : "", status, category,
                      safe);
}

/* a message of `category`, logged if that category or logAll is on */
static void vlogmsg(Instance* inst, fmi2Status status, unsigned category, const char* fmt,
                    va_list args) {
    char text[512];
    if (!inst || !(inst->log & (category | SF_LOG_ALL))) return;
    vsnprintf(text, sizeof text, fmt, args);
    emit(&inst->functions, inst->name, status, SF_CATEGORY[category == SF_LOG_ERROR ? 0 : 1],
         text);
}

/* an informational message (category logAll) */
static void info(Instance* inst, const char* fmt, ...) {
    va_list args;
    va_start(args, fmt);
    vlogmsg(inst, fmi2OK, SF_LOG_ALL, fmt, args);
    va_end(args);
}

/* an error: logged (category logStatusError), the instance goes to the error state */
static fmi2Status fail(Instance* inst, const char* fmt, ...) {
    va_list args;
    va_start(args, fmt);
    vlogmsg(inst, fmi2Error, SF_LOG_ERROR, fmt, args);
    va_end(args);
    inst->state = SF_ERROR;
    return fmi2Error;
}

/* 1 if `fn` may be called in the instance's state (mask of states), else logs why */
static int allowed(Instance* inst, const char* fn, unsigned mask) {
    if (!inst) return 0;
    if (inst->state & mask) return 1;
    fail(inst, "%s is not allowed in state %s (FMI 2.0 state machine of %s)", fn,
         state_name(inst->state),
         inst->type == fmi2CoSimulation ? "co-simulation" : "model exchange");
    return 0;
}

static void set_state(Instance* inst, unsigned state) {
    inst->state = state;
    info(inst, "state %s at t = %.16g s", state_name(state), inst->time);
}

/* dx = f(x, w, u, p) and out = g(x, w, u, p) at the instance's inputs and parameters */
static int evaluate(Instance* inst, const double* x, double* dx, double* out) {
    inst->arg[0] = x;
    inst->arg[1] = inst->w;
    inst->arg[2] = inst->u;
    inst->arg[3] = inst->p;
    inst->res[0] = dx;
    inst->res[1] = out;
    return SF_EVAL(inst->arg, inst->res, inst->iw, inst->work, 0);
}

static int refresh(Instance* inst) { return evaluate(inst, inst->x, inst->dx, inst->out); }

/* one controller sample at the current time (no-op without a controller) */
static int sample(Instance* inst) {
#if SF_CONTROLLED
    double y[SF_MAX1(SF_NY)], xk_next[SF_MAX1(SF_NK)];
    int i, j;
    if (refresh(inst)) return 1;
    for (i = 0; i < SF_NY; i++) y[i] = inst->out[SF_Y_OFFSET + i];
    for (i = 0; i < SF_NU; i++) {
        double v = 0.0;
        for (j = 0; j < SF_NK; j++) v += SF_CK[i * SF_MAX1(SF_NK) + j] * inst->xk[j];
        for (j = 0; j < SF_NY; j++) v += SF_DK[i * SF_MAX1(SF_NY) + j] * y[j];
        inst->u[i] = v;
    }
    for (i = 0; i < SF_NK; i++) {
        double v = 0.0;
        for (j = 0; j < SF_NK; j++) v += SF_AK[i * SF_MAX1(SF_NK) + j] * inst->xk[j];
        for (j = 0; j < SF_NY; j++) v += SF_BK[i * SF_MAX1(SF_NY) + j] * y[j];
        xk_next[i] = v;
    }
    for (i = 0; i < SF_NK; i++) inst->xk[i] = xk_next[i];
    info(inst, "controller sample %ld at t = %.16g s", inst->sample_index, inst->time);
    inst->sample_index += 1;
#else
    (void)inst;
#endif
    return 0;
}

static double next_sample_time(const Instance* inst) {
    return inst->start_time + (double)inst->sample_index * SF_DT;
}

static int sample_due(const Instance* inst) {
#if SF_CONTROLLED
    return inst->time >= next_sample_time(inst) - SF_TIME_EPS;
#else
    (void)inst;
    return 0;
#endif
}

/* RK4 from inst->time to t_end in equal sub-steps no longer than SF_RK4_STEP */
static int rk4(Instance* inst, double t_end) {
    double span = t_end - inst->time, h;
    long n, s;
    int i;
    if (span <= 0.0) return 0;
    n = (long)ceil(span / SF_RK4_STEP - 1e-9);
    if (n < 1) n = 1;
    h = span / (double)n;
    for (s = 0; s < n; s++) {
        if (evaluate(inst, inst->x, inst->k1, inst->out)) return 1;
        for (i = 0; i < SF_NX; i++) inst->xs[i] = inst->x[i] + 0.5 * h * inst->k1[i];
        if (evaluate(inst, inst->xs, inst->k2, inst->out)) return 1;
        for (i = 0; i < SF_NX; i++) inst->xs[i] = inst->x[i] + 0.5 * h * inst->k2[i];
        if (evaluate(inst, inst->xs, inst->k3, inst->out)) return 1;
        for (i = 0; i < SF_NX; i++) inst->xs[i] = inst->x[i] + h * inst->k3[i];
        if (evaluate(inst, inst->xs, inst->k4, inst->out)) return 1;
        for (i = 0; i < SF_NX; i++)
            inst->x[i] += h / 6.0 * (inst->k1[i] + 2.0 * inst->k2[i] + 2.0 * inst->k3[i]
                                     + inst->k4[i]);
    }
    inst->time = t_end;
    return 0;
}

static void reset_values(Instance* inst) {
    int i;
    inst->time = inst->start_time = 0.0;
    inst->sample_index = 0;
    for (i = 0; i < SF_MAX1(SF_NX); i++) inst->x[i] = 0.0;
    for (i = 0; i < SF_MAX1(SF_NW); i++) inst->w[i] = 0.0;
    for (i = 0; i < SF_MAX1(SF_NU); i++) inst->u[i] = 0.0;
    for (i = 0; i < SF_MAX1(SF_NK); i++) inst->xk[i] = 0.0;
    for (i = 0; i < SF_NP; i++) inst->p[i] = SF_P_DEFAULT[i];
}

/* what the value reference r is, for messages */
static const char* vr_kind(fmi2ValueReference r) {
    if (r < SF_VR_DX) return "a state";
    if (r < SF_VR_W) return "a state derivative";
    if (r < SF_VR_OUT) return "an input";
    if (r < SF_VR_P) return "an output";
    if (r < SF_NVR) return "a tunable parameter";
    return "unknown";
}

/* 1 if the value reference r may be set in the instance's state (FMI 2.0, fmi2SetReal):
   a state's start value before the end of initialization, an input in any state that
   allows fmi2SetReal, a tunable parameter except in continuous-time mode */
static int settable(const Instance* inst, fmi2ValueReference r) {
    if (r < SF_VR_DX) return (inst->state & (SF_INSTANTIATED | SF_INIT)) != 0;
    if (r >= SF_VR_W && r < SF_VR_OUT) return 1;
    if (r >= SF_VR_P && r < SF_NVR) return inst->state != SF_CONTINUOUS;
    return 0;
}

/* ------------------------------------------------------------------ common functions */
const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char* fmi2GetVersion(void) { return "2.0"; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) {
    Instance* inst = (Instance*)c;
    unsigned bits = 0;
    size_t i;
    int k;
    if (!allowed(inst, "fmi2SetDebugLogging", SF_ANY)) return fmi2Error;
    if (n == 0) {
        bits = SF_LOG_ERROR | SF_LOG_ALL;
    } else {
        if (!cats) return fail(inst, "fmi2SetDebugLogging: %u categories but no list",
                               (unsigned)n);
        for (i = 0; i < n; i++) {
            for (k = 0; k < SF_NCATEGORIES; k++)
                if (cats[i] && strcmp(cats[i], SF_CATEGORY[k]) == 0) break;
            if (k == SF_NCATEGORIES)
                return fail(inst, "fmi2SetDebugLogging: log category \"%s\" is not one of this "
                            "FMU's (logStatusError, logAll)", cats[i] ? cats[i] : "(null)");
            bits |= 1u << k;
        }
    }
    if (on) inst->log |= bits;
    else inst->log &= ~bits;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions* functions,
                              fmi2Boolean visible, fmi2Boolean logging) {
    Instance* inst;
    (void)resources;
    (void)visible;
    if (!functions || !functions->allocateMemory || !functions->freeMemory) return NULL;
    if (!guid || strcmp(guid, SF_GUID) != 0) {
        char text[256];
        snprintf(text, sizeof text, "fmi2Instantiate: GUID %s does not match this FMU's %s",
                 guid ? guid : "(null)", SF_GUID);
        emit(functions, name, fmi2Error, SF_CATEGORY[0], text);
        return NULL;
    }
    if (type != fmi2ModelExchange && type != fmi2CoSimulation) {
        char text[256];
        snprintf(text, sizeof text, "fmi2Instantiate: fmuType %d is neither "
                 "fmi2ModelExchange (0) nor fmi2CoSimulation (1)", (int)type);
        emit(functions, name, fmi2Error, SF_CATEGORY[0], text);
        return NULL;
    }
    inst = (Instance*)functions->allocateMemory(1, sizeof(Instance));
    if (!inst) return NULL;
    memcpy((void*)&inst->functions, functions, sizeof(fmi2CallbackFunctions));
    strncpy(inst->name, name ? name : "", sizeof(inst->name) - 1);
    inst->type = type;
    inst->log = SF_LOG_ERROR | (logging ? SF_LOG_ALL : 0u);
    reset_values(inst);
    set_state(inst, SF_INSTANTIATED);
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance* inst = (Instance*)c;
    if (inst) inst->functions.freeMemory(inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop) {
    Instance* inst = (Instance*)c;
    (void)tol_defined;
    (void)tol;
    (void)stop_defined;
    (void)stop;
    if (!allowed(inst, "fmi2SetupExperiment", SF_INSTANTIATED)) return fmi2Error;
    if (!isfinite(start))
        return fail(inst, "fmi2SetupExperiment: startTime = %g is not a finite number", start);
    inst->time = inst->start_time = start;
    inst->sample_index = 0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance* inst = (Instance*)c;
    if (!allowed(inst, "fmi2EnterInitializationMode", SF_INSTANTIATED)) return fmi2Error;
    set_state(inst, SF_INIT);
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance* inst = (Instance*)c;
    if (!allowed(inst, "fmi2ExitInitializationMode", SF_INIT)) return fmi2Error;
    /* no controller sample here: model exchange takes the first in the first
       fmi2NewDiscreteStates, co-simulation in the first fmi2DoStep, each with the inputs
       as they are then */
    set_state(inst, inst->type == fmi2CoSimulation ? SF_STEP : SF_EVENT);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    Instance* inst = (Instance*)c;
    if (!allowed(inst, "fmi2Terminate", SF_EVENT | SF_CONTINUOUS | SF_STEP)) return fmi2Error;
    set_state(inst, SF_TERMINATED);
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Instance* inst = (Instance*)c;
    if (!allowed(inst, "fmi2Reset", SF_ANY)) return fmi2Error;
    reset_values(inst);
    set_state(inst, SF_INSTANTIATED);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    Instance* inst = (Instance*)c;
    size_t i;
    int fresh = 0;
    if (!allowed(inst, "fmi2GetReal", SF_AFTER_INIT)) return fmi2Error;
    if (nvr > 0 && (!vr || !value)) return fail(inst, "fmi2GetReal: a NULL array");
    for (i = 0; i < nvr; i++)
        if (vr[i] >= SF_NVR)
            return fail(inst, "fmi2GetReal: value reference %u is not one of this FMU's "
                        "(0 to %d)", (unsigned)vr[i], SF_NVR - 1);
    for (i = 0; i < nvr; i++) {
        fmi2ValueReference r = vr[i];
        if (!fresh && ((r >= SF_VR_DX && r < SF_VR_W) || (r >= SF_VR_OUT && r < SF_VR_P))) {
            if (refresh(inst)) return fail(inst, "fmi2GetReal: the model function failed");
            fresh = 1;
        }
        if (r < SF_VR_DX) value[i] = inst->x[r - SF_VR_X];
        else if (r < SF_VR_W) value[i] = inst->dx[r - SF_VR_DX];
        else if (r < SF_VR_U) value[i] = inst->w[r - SF_VR_W];
        else if (r < SF_VR_OUT) value[i] = inst->u[r - SF_VR_U];
        else if (r < SF_VR_P) value[i] = inst->out[r - SF_VR_OUT];
        else value[i] = inst->p[SF_P_VAR[r - SF_VR_P]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    Instance* inst = (Instance*)c;
    size_t i;
    if (!allowed(inst, "fmi2SetReal",
                 SF_INSTANTIATED | SF_INIT | SF_EVENT | SF_CONTINUOUS | SF_STEP))
        return fmi2Error;
    if (nvr > 0 && (!vr || !value)) return fail(inst, "fmi2SetReal: a NULL array");
    for (i = 0; i < nvr; i++) /* all checked before any is set */
        if (vr[i] >= SF_NVR || !settable(inst, vr[i]))
            return fail(inst, "fmi2SetReal: value reference %u (%s) cannot be set in state %s",
                        (unsigned)vr[i], vr_kind(vr[i]), state_name(inst->state));
    for (i = 0; i < nvr; i++) {
        fmi2ValueReference r = vr[i];
        if (r < SF_VR_DX) inst->x[r - SF_VR_X] = value[i];
        else if (r < SF_VR_U) inst->w[r - SF_VR_W] = value[i];
        else if (r < SF_VR_OUT) inst->u[r - SF_VR_U] = value[i];
        else inst->p[SF_P_VAR[r - SF_VR_P]] = value[i];
    }
    return fmi2OK;
}

/* this FMU has no Integer, Boolean or String variables: only empty calls succeed */
#define SF_NO_VARIABLES(kind, type)                                                        \
    fmi2Status fmi2Get##kind(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,   \
                             type value[]) {                                              \
        Instance* inst = (Instance*)c;                                                     \
        (void)vr;                                                                          \
        (void)value;                                                                       \
        if (!allowed(inst, "fmi2Get" #kind, SF_AFTER_INIT)) return fmi2Error;              \
        if (nvr) return fail(inst, "fmi2Get" #kind ": this FMU has no " #kind " variables"); \
        return fmi2OK;                                                                     \
    }                                                                                      \
    fmi2Status fmi2Set##kind(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,   \
                             const type value[]) {                                        \
        Instance* inst = (Instance*)c;                                                     \
        (void)vr;                                                                          \
        (void)value;                                                                       \
        if (!allowed(inst, "fmi2Set" #kind, SF_INSTANTIATED | SF_INIT | SF_EVENT | SF_STEP)) \
            return fmi2Error;                                                              \
        if (nvr) return fail(inst, "fmi2Set" #kind ": this FMU has no " #kind " variables"); \
        return fmi2OK;                                                                     \
    }
SF_NO_VARIABLES(Integer, fmi2Integer)
SF_NO_VARIABLES(Boolean, fmi2Boolean)
SF_NO_VARIABLES(String, fmi2String)

/* not provided (canGetAndSetFMUstate, canSerializeFMUstate and
   providesDirectionalDerivative are false in modelDescription.xml) */
static fmi2Status unsupported(fmi2Component c, const char* fn) {
    Instance* inst = (Instance*)c;
    if (!inst) return fmi2Error;
    return fail(inst, "%s is not provided by this FMU", fn);
}
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* s) {
    (void)s;
    return unsupported(c, "fmi2GetFMUstate");
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) {
    (void)s;
    return unsupported(c, "fmi2SetFMUstate");
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* s) {
    (void)s;
    return unsupported(c, "fmi2FreeFMUstate");
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t* n) {
    (void)s; (void)n;
    return unsupported(c, "fmi2SerializedFMUstateSize");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    (void)s; (void)b; (void)n;
    return unsupported(c, "fmi2SerializeFMUstate");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate* s) {
    (void)s; (void)b; (void)n;
    return unsupported(c, "fmi2DeSerializeFMUstate");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference k[], size_t nk,
                                        const fmi2Real dk[], fmi2Real du[]) {
    (void)u; (void)nu; (void)k; (void)nk; (void)dk; (void)du;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}

/* ------------------------------------------------------------------ model exchange */
fmi2Status fmi2EnterEventMode(fmi2Component c) {
    Instance* inst = (Instance*)c;
    if (!allowed(inst, "fmi2EnterEventMode", SF_EVENT | SF_CONTINUOUS)) return fmi2Error;
    set_state(inst, SF_EVENT);
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo* info_) {
    Instance* inst = (Instance*)c;
    if (!allowed(inst, "fmi2NewDiscreteStates", SF_EVENT)) return fmi2Error;
    if (!info_) return fail(inst, "fmi2NewDiscreteStates: fmi2EventInfo is NULL");
    if (sample_due(inst) && sample(inst))
        return fail(inst, "fmi2NewDiscreteStates: the model function failed");
    info_->newDiscreteStatesNeeded = fmi2False;
    info_->terminateSimulation = fmi2False;
    info_->nominalsOfContinuousStatesChanged = fmi2False;
    info_->valuesOfContinuousStatesChanged = fmi2False;
    info_->nextEventTimeDefined = SF_CONTROLLED ? fmi2True : fmi2False;
    info_->nextEventTime = SF_CONTROLLED ? next_sample_time(inst) : 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    Instance* inst = (Instance*)c;
    if (!allowed(inst, "fmi2EnterContinuousTimeMode", SF_EVENT)) return fmi2Error;
    set_state(inst, SF_CONTINUOUS);
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean no_set_state,
                                       fmi2Boolean* enter_event_mode, fmi2Boolean* terminate) {
    Instance* inst = (Instance*)c;
    (void)no_set_state;
    if (!allowed(inst, "fmi2CompletedIntegratorStep", SF_CONTINUOUS)) return fmi2Error;
    if (enter_event_mode) *enter_event_mode = fmi2False;
    if (terminate) *terminate = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    Instance* inst = (Instance*)c;
    if (!allowed(inst, "fmi2SetTime", SF_EVENT | SF_CONTINUOUS)) return fmi2Error;
    if (!isfinite(time)) return fail(inst, "fmi2SetTime: time = %g is not finite", time);
    inst->time = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    Instance* inst = (Instance*)c;
    size_t i;
    if (!allowed(inst, "fmi2SetContinuousStates", SF_CONTINUOUS)) return fmi2Error;
    if (nx != SF_NX || (nx && !x))
        return fail(inst, "fmi2SetContinuousStates: nx = %u, this FMU has %d states",
                    (unsigned)nx, SF_NX);
    for (i = 0; i < nx; i++) inst->x[i] = x[i];
    return fmi2OK;
}

#define SF_ME_GETTERS (SF_INIT | SF_EVENT | SF_CONTINUOUS | SF_TERMINATED | SF_ERROR)

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    Instance* inst = (Instance*)c;
    size_t i;
    if (!allowed(inst, "fmi2GetDerivatives", SF_ME_GETTERS)) return fmi2Error;
    if (nx != SF_NX || (nx && !dx))
        return fail(inst, "fmi2GetDerivatives: nx = %u, this FMU has %d states",
                    (unsigned)nx, SF_NX);
    if (refresh(inst)) return fail(inst, "fmi2GetDerivatives: the model function failed");
    for (i = 0; i < nx; i++) dx[i] = inst->dx[i];
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) {
    Instance* inst = (Instance*)c;
    (void)z;
    if (!allowed(inst, "fmi2GetEventIndicators", SF_ME_GETTERS)) return fmi2Error;
    if (nz != 0)
        return fail(inst, "fmi2GetEventIndicators: nz = %u, this FMU has none", (unsigned)nz);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    Instance* inst = (Instance*)c;
    size_t i;
    if (!allowed(inst, "fmi2GetContinuousStates", SF_ME_GETTERS)) return fmi2Error;
    if (nx != SF_NX || (nx && !x))
        return fail(inst, "fmi2GetContinuousStates: nx = %u, this FMU has %d states",
                    (unsigned)nx, SF_NX);
    for (i = 0; i < nx; i++) x[i] = inst->x[i];
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    Instance* inst = (Instance*)c;
    size_t i;
    if (!allowed(inst, "fmi2GetNominalsOfContinuousStates", SF_INSTANTIATED | SF_ME_GETTERS))
        return fmi2Error;
    if (nx != SF_NX || (nx && !x))
        return fail(inst, "fmi2GetNominalsOfContinuousStates: nx = %u, this FMU has %d states",
                    (unsigned)nx, SF_NX);
    for (i = 0; i < nx; i++) x[i] = 1.0;
    return fmi2OK;
}

/* ------------------------------------------------------------------ co-simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    Instance* inst = (Instance*)c;
    (void)vr; (void)order; (void)value;
    if (!allowed(inst, "fmi2SetRealInputDerivatives", SF_INSTANTIATED | SF_INIT | SF_STEP))
        return fmi2Error;
    if (n) return fail(inst, "fmi2SetRealInputDerivatives: the inputs are held, no "
                       "derivatives are taken (canInterpolateInputs is false)");
    return fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    Instance* inst = (Instance*)c;
    (void)vr; (void)order; (void)value;
    if (!allowed(inst, "fmi2GetRealOutputDerivatives", SF_STEP | SF_TERMINATED | SF_ERROR))
        return fmi2Error;
    if (n) return fail(inst, "fmi2GetRealOutputDerivatives: not provided "
                       "(maxOutputDerivativeOrder is 0)");
    return fmi2OK;
}

/* the communication point t is the FMU's time, up to the rounding of an importer's sum of
   steps (SF_TIME_EPS relative to the time, absolute below 1 s) */
static int is_current_time(const Instance* inst, double t) {
    return fabs(t - inst->time) <= SF_TIME_EPS * fmax(1.0, fabs(inst->time));
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_set_state) {
    Instance* inst = (Instance*)c;
    double t_end = t + h;
    (void)no_set_state;
    if (!allowed(inst, "fmi2DoStep", SF_STEP)) return fmi2Error;
    if (!(h > 0.0) || !isfinite(h))
        return fail(inst, "fmi2DoStep: communicationStepSize = %.16g is not allowed; it must "
                    "be > 0", h);
    if (!isfinite(t) || !is_current_time(inst, t))
        return fail(inst, "fmi2DoStep: currentCommunicationPoint = %.16g is not the FMU's time "
                    "%.16g (the start time, or the end of the last step)", t, inst->time);
    inst->time = t;
    while (inst->time < t_end - SF_TIME_EPS) {
        double stop = t_end;
        if (sample_due(inst) && sample(inst))
            return fail(inst, "fmi2DoStep: the model function failed");
#if SF_CONTROLLED
        if (next_sample_time(inst) < stop) stop = next_sample_time(inst);
#endif
        if (rk4(inst, stop)) return fail(inst, "fmi2DoStep: the model function failed");
    }
    inst->time = t_end;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    Instance* inst = (Instance*)c;
    if (!inst) return fmi2Error;
    return fail(inst, "fmi2CancelStep: fmi2DoStep never returns fmi2Pending here, so there "
                "is no step to cancel");
}

#define SF_STATUS_STATES (SF_STEP | SF_TERMINATED)

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* v) {
    (void)s; (void)v;
    if (!allowed((Instance*)c, "fmi2GetStatus", SF_STATUS_STATES)) return fmi2Error;
    return fmi2Discard;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* v) {
    Instance* inst = (Instance*)c;
    if (!allowed(inst, "fmi2GetRealStatus", SF_STATUS_STATES)) return fmi2Error;
    if (s != fmi2LastSuccessfulTime || !v) return fmi2Discard;
    *v = inst->time;
    return fmi2OK;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer* v) {
    (void)s; (void)v;
    if (!allowed((Instance*)c, "fmi2GetIntegerStatus", SF_STATUS_STATES)) return fmi2Error;
    return fmi2Discard;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* v) {
    (void)s; (void)v;
    if (!allowed((Instance*)c, "fmi2GetBooleanStatus", SF_STATUS_STATES)) return fmi2Error;
    return fmi2Discard;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String* v) {
    (void)s; (void)v;
    if (!allowed((Instance*)c, "fmi2GetStringStatus", SF_STATUS_STATES)) return fmi2Error;
    return fmi2Discard;
}
