/*
 * hmc_pid — the study's HMC controller as an FMI 2.0 co-simulation FMU (docs/fmi.md). The FMI 3.0 variant is
 * fmi3/hmc_pid.c; both run the law of hmc_law.h (the built-in controller's, operation for operation).
 *
 * Variables: modelDescription.xml beside this file (value references in hmc_law.h). Units SI: m, rad, rad/s.
 * Build: build.sh OUT.fmu FMI2_HEADER_DIR (gcc -shared -fPIC -O2 -ffp-contract=off -I<FMI 2.0 headers>
 * hmc_pid.c -lm, zipped with modelDescription.xml as binaries/linux64/hmc_pid.so).
 */
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "hmc_law.h"

#define GUID "{5b1f0f3e-8c59-4b7a-9a39-2d6c1e0f4a71}"

typedef struct {
    fmi2CallbackFunctions cb;
    char *name;
    Hmc hmc;
} Fmu;

static void log_msg(Fmu *f, fmi2Status s, const char *msg) {
    if (f->cb.logger) f->cb.logger(f->cb.componentEnvironment, f->name, s, s == fmi2OK ? "log" : "logStatusError", msg);
}

/* ---- FMI 2.0 API ---------------------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    (void)c; (void)on; (void)n; (void)cat;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    (void)resources; (void)visible; (void)logging;
    if (!cb || type != fmi2CoSimulation || !guid || strcmp(guid, GUID) != 0) {
        if (cb && cb->logger) cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                                         "hmc_pid: co-simulation only, and the GUID must match modelDescription.xml");
        return NULL;
    }
    Fmu *f = calloc(1, sizeof(Fmu));
    if (!f) return NULL;
    f->cb = *cb;
    f->name = strdup(name ? name : "hmc_pid");
    set_defaults(&f->hmc);
    return f;
}

void fmi2FreeInstance(fmi2Component comp) {
    Fmu *f = comp;
    if (!f) return;
    free(f->name);
    free(f);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop) {
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    ((Fmu *)comp)->hmc.time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) { (void)comp; return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Fmu *f = comp;
    const char *bad = hmc_initialise(&f->hmc);
    if (bad) {
        log_msg(f, fmi2Error, bad);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) { (void)comp; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component comp) {
    set_defaults(&((Fmu *)comp)->hmc);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    for (size_t k = 0; k < n; k++) {
        double *r = real_ref(&((Fmu *)comp)->hmc, vr[k]);
        if (!r) return fmi2Error;
        v[k] = *r;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Fmu *f = comp;
    for (size_t k = 0; k < n; k++) {
        double *r = real_ref(&f->hmc, vr[k]);
        if (!r || is_output(vr[k])) {
            log_msg(f, fmi2Error, "hmc_pid: fmi2SetReal on a value reference that is not a parameter or input");
            return fmi2Error;
        }
        *r = v[k];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != VR_COG_SHIFT_INPUT) return fmi2Error;
        v[k] = ((Fmu *)comp)->hmc.cog_input;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != VR_COG_SHIFT_INPUT || v[k] < 0 || v[k] > 1) return fmi2Error;
        ((Fmu *)comp)->hmc.cog_input = v[k];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != VR_HOOK_FRAME) return fmi2Error;
        v[k] = ((Fmu *)comp)->hmc.hook_frame;
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != VR_HOOK_FRAME) return fmi2Error;
        ((Fmu *)comp)->hmc.hook_frame = v[k] ? 1 : 0;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    (void)c; (void)vr; (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    (void)c; (void)vr; (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    Fmu *f = comp;
    (void)noSetPrior;
    if (!(h > 0.0)) {
        log_msg(f, fmi2Error, "hmc_pid: communicationStepSize must be > 0");
        return fmi2Error;
    }
    hmc_step(&f->hmc, h);
    f->hmc.time = t + h;
    return fmi2OK;
}

/* Not supported (canGetAndSetFMUstate, canSerializeFMUstate, providesDirectionalDerivative, input
 * derivatives, asynchronous steps are all false in modelDescription.xml). */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { (void)c; (void)s; (void)n; return fmi2Error; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { (void)c; (void)s; (void)b; (void)n; return fmi2Error; }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) { (void)c; (void)b; (void)n; (void)s; return fmi2Error; }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]) {
    (void)c; (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    return fmi2Error;
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)order; (void)v;
    return fmi2Error;
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)order; (void)v;
    return fmi2Error;
}
fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) { (void)c; (void)k; (void)v; return fmi2Error; }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) {
    if (k == fmi2LastSuccessfulTime) { *v = ((Fmu *)c)->hmc.time; return fmi2OK; }
    return fmi2Error;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) { (void)c; (void)k; (void)v; return fmi2Error; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) { (void)c; (void)k; (void)v; return fmi2Error; }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) { (void)c; (void)k; (void)v; return fmi2Error; }
