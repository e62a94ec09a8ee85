/* FMI 2.0 wrapper of a symsusp model (model exchange and co-simulation in one binary).
 *
 * Written for symsusp; the model itself is the CasADi-generated function SF_EVAL
 *   (x, w, u, p) -> (dx/dt, outputs)
 * and everything model-specific (sizes, defaults, controller matrices, GUID) comes from
 * symsusp_fmu_config.h, which `symsusp export fmu` writes next to this file.
 *
 * Value references: states [0, NX), their derivatives [NX, 2 NX), road inputs, actuator
 * commands (absent when a controller is inside), outputs, parameters -- in that order.
 * Co-simulation integrates with the classical Runge-Kutta method (RK4) at the fixed step
 * SF_RK4_STEP (shorter last sub-step so that communication points and controller samples
 * are hit exactly).  A controller inside is the discrete state space
 *   u[k] = Ck xk[k] + Dk y(t_k),  xk[k+1] = Ak xk[k] + Bk y(t_k),  t_k = t0 + k SF_DT,
 * with u held over each sample (zero-order hold); in model exchange t_k are time events.
 * In co-simulation the sample at a communication point t_k is taken at the start of the
 * step from t_k, after the importer has set the inputs at t_k (the measurements see the
 * road at t_k); so the commands read as outputs at t_k are still those of the sample before.
 * No memory is allocated after fmi2Instantiate (which uses the environment's allocator).
 */
#include <math.h>
#include <string.h>

#include "fmi2Functions.h"
#include "symsusp_fmu_config.h"

#define SF_VR_X 0
#define SF_VR_DX (SF_VR_X + SF_NX)
#define SF_VR_W (SF_VR_DX + SF_NX)
#define SF_VR_U (SF_VR_W + SF_NW)
#define SF_VR_OUT (SF_VR_U + SF_NU_IN)
#define SF_VR_P (SF_VR_OUT + SF_NO)
#define SF_NVR (SF_VR_P + SF_NP)
#define SF_MAX1(n) ((n) > 0 ? (n) : 1)
#define SF_TIME_EPS 1e-9

typedef struct {
    fmi2CallbackFunctions functions;
    char name[128];
    fmi2Type type;
    int logging;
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

static void logmsg(Instance* inst, fmi2Status status, const char* message) {
    if (inst && inst->functions.logger && (inst->logging || status >= fmi2Error))
        inst->functions.logger(inst->functions.componentEnvironment, inst->name, status,
                               status >= fmi2Error ? "logStatusError" : "logAll", "%s",
                               message);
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

/* ------------------------------------------------------------------ common functions */
const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char* fmi2GetVersion(void) { return "2.0"; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) {
    (void)n;
    (void)cats;
    if (!c) return fmi2Error;
    ((Instance*)c)->logging = on ? 1 : 0;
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
        if (functions->logger)
            functions->logger(functions->componentEnvironment, name ? name : "?", fmi2Error,
                              "logStatusError", "GUID %s does not match this FMU's %s",
                              guid ? guid : "(null)", SF_GUID);
        return NULL;
    }
    inst = (Instance*)functions->allocateMemory(1, sizeof(Instance));
    if (!inst) return NULL;
    memcpy((void*)&inst->functions, functions, sizeof(fmi2CallbackFunctions));
    strncpy(inst->name, name ? name : "", sizeof(inst->name) - 1);
    inst->type = type;
    inst->logging = logging ? 1 : 0;
    reset_values(inst);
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
    if (!inst) return fmi2Error;
    inst->time = inst->start_time = start;
    inst->sample_index = 0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return c ? fmi2OK : fmi2Error; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance* inst = (Instance*)c;
    if (!inst) return fmi2Error;
    /* co-simulation takes the first controller sample here; model exchange in the first
       fmi2NewDiscreteStates, which the importer calls right after this function */
    if (inst->type == fmi2CoSimulation && sample_due(inst) && sample(inst)) return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { return c ? fmi2OK : fmi2Error; }

fmi2Status fmi2Reset(fmi2Component c) {
    if (!c) return fmi2Error;
    reset_values((Instance*)c);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    Instance* inst = (Instance*)c;
    size_t i;
    int fresh = 0;
    if (!inst) return fmi2Error;
    for (i = 0; i < nvr; i++) {
        fmi2ValueReference r = vr[i];
        if (!fresh && ((r >= SF_VR_DX && r < SF_VR_W) || (r >= SF_VR_OUT && r < SF_VR_P))) {
            if (refresh(inst)) {
                logmsg(inst, fmi2Error, "the model function failed");
                return fmi2Error;
            }
            fresh = 1;
        }
        if (r < SF_VR_DX) value[i] = inst->x[r - SF_VR_X];
        else if (r < SF_VR_W) value[i] = inst->dx[r - SF_VR_DX];
        else if (r < SF_VR_U) value[i] = inst->w[r - SF_VR_W];
        else if (r < SF_VR_OUT) value[i] = inst->u[r - SF_VR_U];
        else if (r < SF_VR_P) value[i] = inst->out[r - SF_VR_OUT];
        else if (r < SF_NVR) value[i] = inst->p[r - SF_VR_P];
        else {
            logmsg(inst, fmi2Error, "fmi2GetReal: unknown value reference");
            return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    Instance* inst = (Instance*)c;
    size_t i;
    if (!inst) return fmi2Error;
    for (i = 0; i < nvr; i++) {
        fmi2ValueReference r = vr[i];
        if (r < SF_VR_DX) inst->x[r - SF_VR_X] = value[i];
        else if (r >= SF_VR_W && r < SF_VR_U) inst->w[r - SF_VR_W] = value[i];
        else if (r >= SF_VR_U && r < SF_VR_OUT) inst->u[r - SF_VR_U] = value[i];
        else if (r >= SF_VR_P && r < SF_NVR) inst->p[r - SF_VR_P] = value[i];
        else {
            logmsg(inst, fmi2Error, "fmi2SetReal: the value reference is not settable");
            return fmi2Error;
        }
    }
    return fmi2OK;
}

#define SF_NO_VARIABLES(kind, type)                                                        \
    fmi2Status fmi2Get##kind(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,   \
                             type value[]) {                                              \
        (void)vr;                                                                          \
        (void)value;                                                                       \
        return (c && nvr == 0) ? fmi2OK : fmi2Error;                                       \
    }                                                                                      \
    fmi2Status fmi2Set##kind(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,   \
                             const type value[]) {                                        \
        (void)vr;                                                                          \
        (void)value;                                                                       \
        return (c && nvr == 0) ? fmi2OK : fmi2Error;                                       \
    }
SF_NO_VARIABLES(Integer, fmi2Integer)
SF_NO_VARIABLES(Boolean, fmi2Boolean)
SF_NO_VARIABLES(String, fmi2String)

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t* n) {
    (void)c; (void)s; (void)n;
    return fmi2Error;
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    (void)c; (void)s; (void)b; (void)n;
    return fmi2Error;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate* s) {
    (void)c; (void)s; (void)b; (void)n;
    return fmi2Error;
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference k[], size_t nk,
                                        const fmi2Real dk[], fmi2Real du[]) {
    (void)c; (void)u; (void)nu; (void)k; (void)nk; (void)dk; (void)du;
    return fmi2Error;
}

/* ------------------------------------------------------------------ model exchange */
fmi2Status fmi2EnterEventMode(fmi2Component c) { return c ? fmi2OK : fmi2Error; }

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo* info) {
    Instance* inst = (Instance*)c;
    if (!inst || !info) return fmi2Error;
    if (sample_due(inst) && sample(inst)) return fmi2Error;
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = SF_CONTROLLED ? fmi2True : fmi2False;
    info->nextEventTime = SF_CONTROLLED ? next_sample_time(inst) : 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { return c ? fmi2OK : fmi2Error; }

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean no_set_state,
                                       fmi2Boolean* enter_event_mode, fmi2Boolean* terminate) {
    (void)no_set_state;
    if (!c) return fmi2Error;
    if (enter_event_mode) *enter_event_mode = fmi2False;
    if (terminate) *terminate = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    if (!c) return fmi2Error;
    ((Instance*)c)->time = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    Instance* inst = (Instance*)c;
    size_t i;
    if (!inst || nx != SF_NX) return fmi2Error;
    for (i = 0; i < nx; i++) inst->x[i] = x[i];
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    Instance* inst = (Instance*)c;
    size_t i;
    if (!inst || nx != SF_NX) return fmi2Error;
    if (refresh(inst)) {
        logmsg(inst, fmi2Error, "the model function failed");
        return fmi2Error;
    }
    for (i = 0; i < nx; i++) dx[i] = inst->dx[i];
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) {
    (void)z;
    return (c && nz == 0) ? fmi2OK : fmi2Error;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    Instance* inst = (Instance*)c;
    size_t i;
    if (!inst || nx != SF_NX) return fmi2Error;
    for (i = 0; i < nx; i++) x[i] = inst->x[i];
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    size_t i;
    if (!c || nx != SF_NX) return fmi2Error;
    for (i = 0; i < nx; i++) x[i] = 1.0;
    return fmi2OK;
}

/* ------------------------------------------------------------------ co-simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)order; (void)value;
    return (c && n == 0) ? fmi2OK : fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)order; (void)value;
    return (c && n == 0) ? fmi2OK : fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_set_state) {
    Instance* inst = (Instance*)c;
    double t_end = t + h;
    (void)no_set_state;
    if (!inst || h < 0.0) return fmi2Error;
    inst->time = t;
    while (inst->time < t_end - SF_TIME_EPS) {
        double stop = t_end;
        if (sample_due(inst) && sample(inst)) return fmi2Error;
#if SF_CONTROLLED
        if (next_sample_time(inst) < stop) stop = next_sample_time(inst);
#endif
        if (rk4(inst, stop)) {
            logmsg(inst, fmi2Error, "the model function failed");
            return fmi2Error;
        }
    }
    inst->time = t_end;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* v) {
    (void)c; (void)s; (void)v;
    return fmi2Discard;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* v) {
    Instance* inst = (Instance*)c;
    if (!inst || s != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = inst->time;
    return fmi2OK;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer* v) {
    (void)c; (void)s; (void)v;
    return fmi2Discard;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* v) {
    (void)c; (void)s; (void)v;
    return fmi2Discard;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String* v) {
    (void)c; (void)s; (void)v;
    return fmi2Discard;
}
