/*
 * hmc_pid — the study's HMC controller as an FMI 3.0 co-simulation FMU (docs/fmi.md): the law of ../hmc_law.h
 * (the same as the FMI 2.0 FMU ../hmc_pid.c, operation for operation) behind the FMI 3.0 entry points.
 *
 * Variables: modelDescription.xml beside this file (the FMI 2.0 FMU's, as Float64/Int32/Boolean, value
 * references in hmc_law.h, plus the independent variable `time`). Co-simulation only, no event mode, no early
 * return; every function of fmi3Functions.h exists, those this FMU does not support return fmi3Error with a
 * log message. Build: ../build.sh OUT.fmu FMI3_HEADER_DIR examples/fmu/hmc_pid/fmi3 (binaries/x86_64-linux/).
 */
#include <stdlib.h>
#include <stdio.h>
#include <string.h>

#include "fmi3Functions.h"
#include "../hmc_law.h"

#define INSTANTIATION_TOKEN "{5b1f0f3e-8c59-4b7a-9a39-2d6c1e0f4a71}"
enum { VR_TIME = 70 }; /* the independent variable */

typedef struct {
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    Hmc hmc;
} Fmu;

static void log_msg(Fmu *f, fmi3Status s, const char *msg) {
    if (f->log) f->log(f->env, s, s == fmi3OK ? "log" : "logStatusError", msg);
}

static fmi3Status unsupported(fmi3Instance instance, const char *function) {
    char msg[160];
    snprintf(msg, sizeof msg, "hmc_pid: %s is not supported (co-simulation without event mode only)", function);
    if (instance) log_msg(instance, fmi3Error, msg);
    return fmi3Error;
}

/* ---- What this FMU supports ----------------------------------------------------------------------- */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t n, const fmi3String cat[]) {
    (void)instance; (void)loggingOn; (void)n; (void)cat;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resourcePath,
                                         fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed, const fmi3ValueReference required[],
                                         size_t nRequired, fmi3InstanceEnvironment env,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)name; (void)resourcePath; (void)visible; (void)loggingOn; (void)earlyReturnAllowed; (void)required;
    (void)intermediateUpdate;
    if (!token || strcmp(token, INSTANTIATION_TOKEN) != 0 || eventModeUsed || nRequired != 0) {
        if (logMessage) logMessage(env, fmi3Error, "logStatusError",
                                   "hmc_pid: the instantiation token must match modelDescription.xml; no event "
                                   "mode, no intermediate variables");
        return NULL;
    }
    Fmu *f = calloc(1, sizeof(Fmu));
    if (!f) return NULL;
    f->env = env;
    f->log = logMessage;
    set_defaults(&f->hmc);
    return f;
}

void fmi3FreeInstance(fmi3Instance instance) { free(instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    ((Fmu *)instance)->hmc.time = startTime;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    Fmu *f = instance;
    const char *bad = hmc_initialise(&f->hmc);
    if (bad) {
        log_msg(f, fmi3Error, bad);
        return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance) { (void)instance; return fmi3OK; }

fmi3Status fmi3Reset(fmi3Instance instance) {
    set_defaults(&((Fmu *)instance)->hmc);
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues) {
    Fmu *f = instance;
    if (nValues != nvr) return unsupported(instance, "fmi3GetFloat64 of arrays");
    for (size_t k = 0; k < nvr; k++) {
        double *r = vr[k] == VR_TIME ? &f->hmc.time : real_ref(&f->hmc, vr[k]);
        if (!r) {
            log_msg(f, fmi3Error, "hmc_pid: fmi3GetFloat64 on a value reference that is not a Float64 variable");
            return fmi3Error;
        }
        values[k] = *r;
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues) {
    Fmu *f = instance;
    if (nValues != nvr) return unsupported(instance, "fmi3SetFloat64 of arrays");
    for (size_t k = 0; k < nvr; k++) {
        double *r = real_ref(&f->hmc, vr[k]);
        if (!r || is_output(vr[k])) {
            log_msg(f, fmi3Error, "hmc_pid: fmi3SetFloat64 on a value reference that is not a parameter or input");
            return fmi3Error;
        }
        *r = values[k];
    }
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[],
                        size_t nValues) {
    if (nValues != nvr) return unsupported(instance, "fmi3GetInt32 of arrays");
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] != VR_COG_SHIFT_INPUT) return fmi3Error;
        values[k] = ((Fmu *)instance)->hmc.cog_input;
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[],
                        size_t nValues) {
    if (nValues != nvr) return unsupported(instance, "fmi3SetInt32 of arrays");
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] != VR_COG_SHIFT_INPUT || values[k] < 0 || values[k] > 1) {
            log_msg(instance, fmi3Error, "hmc_pid: cog_shift_input is 0 (gyroscope angle) or 1 (root height)");
            return fmi3Error;
        }
        ((Fmu *)instance)->hmc.cog_input = values[k];
    }
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues) {
    if (nValues != nvr) return unsupported(instance, "fmi3GetBoolean of arrays");
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] != VR_HOOK_FRAME) return fmi3Error;
        values[k] = ((Fmu *)instance)->hmc.hook_frame != 0;
    }
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean values[], size_t nValues) {
    if (nValues != nvr) return unsupported(instance, "fmi3SetBoolean of arrays");
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] != VR_HOOK_FRAME) return fmi3Error;
        ((Fmu *)instance)->hmc.hook_frame = values[k] ? 1 : 0;
    }
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetFMUStatePrior,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime) {
    Fmu *f = instance;
    (void)noSetFMUStatePrior;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = f->hmc.time;
    if (!(h > 0.0)) {
        log_msg(f, fmi3Error, "hmc_pid: communicationStepSize must be > 0");
        return fmi3Error;
    }
    hmc_step(&f->hmc, h);
    f->hmc.time = t + h;
    *lastSuccessfulTime = f->hmc.time;
    return fmi3OK;
}

/* ---- Not supported (modelDescription.xml: co-simulation without event mode, no FMU state, no derivatives,
 * no clocks): every other function of fmi3Functions.h returns fmi3Error with a log message. --------------- */

#pragma GCC diagnostic ignored "-Wunused-parameter"

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String resourcePath,
                                          fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment env,
                                          fmi3LogMessageCallback logMessage) {
    if (logMessage) logMessage(env, fmi3Error, "logStatusError", "hmc_pid: co-simulation only");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String name, fmi3String token, fmi3String resourcePath,
                                               fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment env, fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    if (logMessage) logMessage(env, fmi3Error, "logStatusError", "hmc_pid: co-simulation only");
    return NULL;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) { return unsupported(instance, "fmi3EnterEventMode"); }
/* The getters and setters of the types this FMU has no variables of (every type but Float64, Int32 and Boolean):
 * each is refused. */
#define REFUSED_GET_SET(T) \
    fmi3Status fmi3Get##T(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
        size_t nValueReferences, fmi3##T values[], size_t nValues) { return unsupported(instance, "fmi3Get" #T); } \
    fmi3Status fmi3Set##T(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
        size_t nValueReferences, const fmi3##T values[], size_t nValues) { return unsupported(instance, "fmi3Set" #T); }
REFUSED_GET_SET(Float32)
REFUSED_GET_SET(Int8)
REFUSED_GET_SET(UInt8)
REFUSED_GET_SET(Int16)
REFUSED_GET_SET(UInt16)
REFUSED_GET_SET(UInt32)
REFUSED_GET_SET(Int64)
REFUSED_GET_SET(UInt64)
REFUSED_GET_SET(String)
fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
    size_t valueSizes[], fmi3Binary values[], size_t nValues) { return unsupported(instance, "fmi3GetBinary"); }
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
    fmi3Clock values[]) { return unsupported(instance, "fmi3GetClock"); }
fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
    const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
    { return unsupported(instance, "fmi3SetBinary"); }
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
    const fmi3Clock values[]) { return unsupported(instance, "fmi3SetClock"); }
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
    size_t* nDependencies) { return unsupported(instance, "fmi3GetNumberOfVariableDependencies"); }
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
    size_t elementIndicesOfDependent[], fmi3ValueReference independents[], size_t elementIndicesOfIndependents[],
    fmi3DependencyKind dependencyKinds[], size_t nDependencies)
    { return unsupported(instance, "fmi3GetVariableDependencies"); }
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState* FMUState)
    { return unsupported(instance, "fmi3GetFMUState"); }
fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
    { return unsupported(instance, "fmi3SetFMUState"); }
fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState* FMUState)
    { return unsupported(instance, "fmi3FreeFMUState"); }
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t* size)
    { return unsupported(instance, "fmi3SerializedFMUStateSize"); }
fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
    size_t size) { return unsupported(instance, "fmi3SerializeFMUState"); }
fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
    fmi3FMUState* FMUState) { return unsupported(instance, "fmi3DeserializeFMUState"); }
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
    fmi3Float64 sensitivity[], size_t nSensitivity) { return unsupported(instance, "fmi3GetDirectionalDerivative"); }
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
    fmi3Float64 sensitivity[], size_t nSensitivity) { return unsupported(instance, "fmi3GetAdjointDerivative"); }
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
    { return unsupported(instance, "fmi3EnterConfigurationMode"); }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
    { return unsupported(instance, "fmi3ExitConfigurationMode"); }
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
    { return unsupported(instance, "fmi3GetIntervalDecimal"); }
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
    { return unsupported(instance, "fmi3GetIntervalFraction"); }
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, fmi3Float64 shifts[]) { return unsupported(instance, "fmi3GetShiftDecimal"); }
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[])
    { return unsupported(instance, "fmi3GetShiftFraction"); }
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, const fmi3Float64 intervals[])
    { return unsupported(instance, "fmi3SetIntervalDecimal"); }
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
    { return unsupported(instance, "fmi3SetIntervalFraction"); }
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, const fmi3Float64 shifts[]) { return unsupported(instance, "fmi3SetShiftDecimal"); }
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
    { return unsupported(instance, "fmi3SetShiftFraction"); }
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
    { return unsupported(instance, "fmi3EvaluateDiscreteStates"); }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean* discreteStatesNeedUpdate,
    fmi3Boolean* terminateSimulation, fmi3Boolean* nominalsOfContinuousStatesChanged,
    fmi3Boolean* valuesOfContinuousStatesChanged, fmi3Boolean* nextEventTimeDefined, fmi3Float64* nextEventTime)
    { return unsupported(instance, "fmi3UpdateDiscreteStates"); }
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
    { return unsupported(instance, "fmi3EnterContinuousTimeMode"); }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
    fmi3Boolean* enterEventMode, fmi3Boolean* terminateSimulation)
    { return unsupported(instance, "fmi3CompletedIntegratorStep"); }
fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) { return unsupported(instance, "fmi3SetTime"); }
fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
    size_t nContinuousStates) { return unsupported(instance, "fmi3SetContinuousStates"); }
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
    size_t nContinuousStates) { return unsupported(instance, "fmi3GetContinuousStateDerivatives"); }
fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators)
    { return unsupported(instance, "fmi3GetEventIndicators"); }
fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates)
    { return unsupported(instance, "fmi3GetContinuousStates"); }
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates)
    { return unsupported(instance, "fmi3GetNominalsOfContinuousStates"); }
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t* nEventIndicators)
    { return unsupported(instance, "fmi3GetNumberOfEventIndicators"); }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t* nContinuousStates)
    { return unsupported(instance, "fmi3GetNumberOfContinuousStates"); }
fmi3Status fmi3EnterStepMode(fmi3Instance instance) { return unsupported(instance, "fmi3EnterStepMode"); }
fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
    size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
    { return unsupported(instance, "fmi3GetOutputDerivatives"); }
fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
    fmi3Float64 activationTime) { return unsupported(instance, "fmi3ActivateModelPartition"); }
