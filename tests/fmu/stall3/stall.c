/*
 * stall (FMI 3.0) — a test FMU for the controller node's FMI 3.0 step rules (tests/fmu_controller.rs,
 * docs/fmi.md "Faults"): y = u, and every fmi3DoStep first sleeps `stall` seconds (parameter); `mode`
 * (parameter) 1 returns fmi3Discard from every second step, 2 sets terminateSimulation in the first step.
 * Not a controller. Only the functions the controller node binds are defined (an FMI 3.0 importer that binds
 * every function, such as FMPy, refuses it).
 */
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi3Functions.h"

typedef struct {
    double stall, u, y, time;
    int mode, steps;
} Stall;

enum { VR_STALL, VR_U, VR_Y, VR_MODE, VR_TIME };

fmi3Instance fmi3InstantiateCoSimulation(fmi3String n, fmi3String t, fmi3String r, fmi3Boolean v, fmi3Boolean l,
                                         fmi3Boolean e, fmi3Boolean a, const fmi3ValueReference q[], size_t nq,
                                         fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                                         fmi3IntermediateUpdateCallback iu) {
    (void)n; (void)t; (void)r; (void)v; (void)l; (void)a; (void)q; (void)nq; (void)env; (void)log; (void)iu;
    if (e) return NULL;
    return calloc(1, sizeof(Stall));
}
void fmi3FreeInstance(fmi3Instance c) { free(c); }
fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean td, fmi3Float64 tol, fmi3Float64 start,
                                       fmi3Boolean sd, fmi3Float64 stop) {
    (void)td; (void)tol; (void)sd; (void)stop;
    ((Stall *)c)->time = start;
    return fmi3OK;
}
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) { (void)c; return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance c) { (void)c; return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) { memset(c, 0, sizeof(Stall)); return fmi3OK; }
static double *ref(Stall *s, fmi3ValueReference vr) {
    return vr == VR_STALL ? &s->stall : vr == VR_U ? &s->u : vr == VR_Y ? &s->y : vr == VR_TIME ? &s->time : NULL;
}
fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Float64 v[], size_t nv) {
    if (nv != n) return fmi3Error;
    for (size_t k = 0; k < n; k++) { double *r = ref(c, vr[k]); if (!r) return fmi3Error; v[k] = *r; }
    return fmi3OK;
}
fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Float64 v[],
                          size_t nv) {
    if (nv != n) return fmi3Error;
    for (size_t k = 0; k < n; k++) {
        double *r = ref(c, vr[k]);
        if (!r || vr[k] == VR_Y || vr[k] == VR_TIME) return fmi3Error;
        *r = v[k];
    }
    return fmi3OK;
}
fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Int32 v[], size_t nv) {
    if (nv != n) return fmi3Error;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != VR_MODE) return fmi3Error;
        ((Stall *)c)->mode = v[k];
    }
    return fmi3OK;
}
fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Boolean v[],
                          size_t nv) {
    (void)c; (void)vr; (void)v; (void)nv;
    return n ? fmi3Error : fmi3OK;
}
fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean p, fmi3Boolean *event,
                      fmi3Boolean *terminate, fmi3Boolean *early, fmi3Float64 *last) {
    Stall *s = c;
    (void)p;
    *event = fmi3False;
    *terminate = fmi3False;
    *early = fmi3False;
    *last = t;
    if (s->stall > 0.0) {
        struct timespec d = {(time_t)s->stall, (long)((s->stall - (double)(time_t)s->stall) * 1e9)};
        nanosleep(&d, NULL);
    }
    s->steps++;
    if (s->mode == 1 && s->steps % 2 == 0) return fmi3Discard;
    if (s->mode == 2) {
        *terminate = fmi3True;
        return fmi3OK;
    }
    s->y = s->u;
    s->time = t + h;
    *last = s->time;
    return fmi3OK;
}
