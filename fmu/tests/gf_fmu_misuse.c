/*
 * gf_fmu_misuse -- FMI misuse sweep, FMU state continuations, instance life cycles (built with ASan + UBSan;
 * LeakSanitizer reports any leak at exit). Driven by tests/test_fmu_misuse.py.
 *
 *   gf_fmu_misuse misuse3 | misuse2 | state3 | state2 | cycles | instances | all
 *   gf_fmu_misuse leak-canary    loses one FMU state on purpose: LeakSanitizer must report it
 *
 * Prints one "PASS name" or "FAIL file:line: ..." line per check group and exits 1 if any check failed.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmi3Functions.h"
#include "gf_fmu_populations.h"
#include "gf_fmu_variables.h"

static int failures, checks;
#define CHECK(cond, ...)                                      \
  do {                                                        \
    checks++;                                                 \
    if (!(cond)) {                                            \
      failures++;                                             \
      printf("FAIL %s:%d: ", __FILE__, __LINE__);             \
      printf(__VA_ARGS__);                                    \
      printf("\n");                                           \
    }                                                         \
  } while (0)

/* ---- loggers that keep the last message ------------------------------------------------------------------- */

typedef struct log_record {
  int count;
  int status;
  char category[64];
  char message[1024];
} log_record;

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
  log_record *log = env;
  log->count++;
  log->status = (int)status;
  snprintf(log->category, sizeof log->category, "%s", category ? category : "");
  snprintf(log->message, sizeof log->message, "%s", message ? message : "");
}

static void logger2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                    fmi2String message, ...) {
  log_record *log = env;
  (void)name;
  log->count++;
  log->status = (int)status;
  snprintf(log->category, sizeof log->category, "%s", category ? category : "");
  va_list args;
  va_start(args, message);
  vsnprintf(log->message, sizeof log->message, message, args);
  va_end(args);
}

/* A refused call: Error status, one more log message in category logStatusError that contains `text`. */
#define REFUSED(log, call, text)                                                                               \
  do {                                                                                                        \
    int before_ = (log).count;                                                                                \
    int status_ = (int)(call);                                                                                \
    CHECK(status_ == 3 && (log).count > before_ && !strcmp((log).category, GF_FMU_LOG_ERROR) &&               \
              strstr((log).message, (text)) != NULL,                                                          \
          "%s: status %d, log \"%s\" (expected Error and a message with \"%s\")", #call, status_,             \
          (log).count > before_ ? (log).message : "(none)", (text));                                          \
  } while (0)

static const char *const population_names[] = {GF_FMU_POPULATION_NAMES};

static void token_of(int version, char token[GF_FMU_TOKEN_LEN]) {
  static gf_fmu_table table;
  if (gf_fmu_table_build(&table, version, population_names, GF_FMU_POPULATION_COUNT) != GF_OK) {
    printf("FAIL: variable table\n");
    exit(1);
  }
  gf_fmu_table_token(&table, token);
}

/* ---- deterministic test events ------------------------------------------------------------------------------- */

typedef struct step_events {
  int32_t count;
  int32_t x[400], y[400], polarity[400], t_us[400];
} step_events;

/* A moving bar on the left half plus scattered events; `salt` varies the pattern between instances. */
static void make_events(step_events *e, int step, unsigned salt, int32_t step_us) {
  uint64_t s = 0x12345678u + (uint64_t)step * 7919u + salt * 104729u;
  e->count = 0;
  for (int k = 0; k < 400; k++) {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    int bar = (step * 3 + k / 40) % 64;
    e->x[k] = (k % 2) ? bar : (int32_t)((s >> 33) % 128);
    e->y[k] = (int32_t)(k % 40);
    e->polarity[k] = (int32_t)((s >> 20) & 1);
    e->t_us[k] = (int32_t)((s >> 40) % (uint64_t)step_us);
    e->count++;
  }
}

typedef struct outputs {
  double f[3];
  int32_t i[2];
  uint32_t spikes[GF_FMU_POPULATION_COUNT];
} outputs;

static const fmi3ValueReference VR_COUNT = 2, VR_X = 3, VR_Y = 4, VR_POL = 5, VR_T = 6;
static const fmi3ValueReference VR_F64_OUT[3] = {10, 11, 14}, VR_I32_OUT[2] = {12, 13};

/* ---- FMI 3.0 ------------------------------------------------------------------------------------------------ */

static fmi3Instance new3(log_record *log, const char *token) {
  return fmi3InstantiateCoSimulation("test", token, NULL, fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0, log,
                                     logger3, NULL);
}

static int init3(fmi3Instance fmu, uint64_t seed) {
  fmi3ValueReference vr_seed = 23;
  if (fmi3EnterInitializationMode(fmu, fmi3False, 0, 0, fmi3False, 0) != fmi3OK) return 0;
  if (fmi3SetUInt64(fmu, &vr_seed, 1, &seed, 1) != fmi3OK) return 0;
  return fmi3ExitInitializationMode(fmu) == fmi3OK;
}

/* Sets the events of one step (capacity 1000) and steps; returns the outputs. */
static int step3(fmi3Instance fmu, double t, double h, const step_events *e, outputs *out) {
  static fmi3Int32 arrays[4][GF_FMU_CAPACITY_DEFAULT];
  memset(arrays, 0, sizeof arrays);
  memcpy(arrays[0], e->x, sizeof e->x);
  memcpy(arrays[1], e->y, sizeof e->y);
  memcpy(arrays[2], e->polarity, sizeof e->polarity);
  memcpy(arrays[3], e->t_us, sizeof e->t_us);
  const fmi3ValueReference vrs[4] = {VR_X, VR_Y, VR_POL, VR_T};
  fmi3Boolean event_needed, terminate, early;
  fmi3Float64 last;
  if (fmi3SetInt32(fmu, &VR_COUNT, 1, &e->count, 1) != fmi3OK) return 0;
  if (fmi3SetInt32(fmu, vrs, 4, &arrays[0][0], 4 * GF_FMU_CAPACITY_DEFAULT) != fmi3OK) return 0;
  if (fmi3DoStep(fmu, t, h, fmi3True, &event_needed, &terminate, &early, &last) != fmi3OK) return 0;
  fmi3ValueReference spike_vrs[GF_FMU_POPULATION_COUNT];
  for (int p = 0; p < GF_FMU_POPULATION_COUNT; p++) spike_vrs[p] = GF_FMU_VR_SPIKES + (fmi3ValueReference)p;
  memset(out, 0, sizeof *out);
  return fmi3GetFloat64(fmu, VR_F64_OUT, 3, out->f, 3) == fmi3OK && fmi3GetInt32(fmu, VR_I32_OUT, 2, out->i, 2) == fmi3OK &&
         fmi3GetUInt32(fmu, spike_vrs, GF_FMU_POPULATION_COUNT, out->spikes, GF_FMU_POPULATION_COUNT) == fmi3OK;
}

/* ---- call-sequence sweep: every function in every state ------------------------------------------------------ */

enum { S_INSTANTIATED = 1, S_CONFIGURATION = 2, S_INITIALIZATION = 4, S_STEP = 8, S_TERMINATED = 16, S_ALL = 31 };
static const char *const state_names[5] = {"Instantiated", "Configuration Mode", "Initialization Mode", "Step Mode",
                                           "Terminated"};

/* Objects the probes pass: a valid FMU state of default parameters, its bytes, scratch buffers. */
static fmi3FMUState donor_state3;
static fmi2FMUstate donor_state2;
static uint8_t *donor_bytes3, *donor_bytes2;
static size_t donor_size3, donor_size2;
static fmi3Float64 f64_buf[4];
static fmi3Int32 i32_buf[4];
static fmi3UInt32 u32_buf[4];
static fmi3UInt64 u64_buf[4];
static const fmi3ValueReference vr_time = 0, vr_seed = 23, vr_count = 2, vr_v = 10, vr_spikes0 = GF_FMU_VR_SPIKES;

typedef struct probe3 {
  const char *name;
  unsigned allowed; /* states in which the standard allows the call; 0 = not provided by this FMU */
  int (*call)(fmi3Instance);
} probe3;

#define P3(name, allowed, ...) {#name, allowed, p3_##name},
#define DEFINE_P3(name, allowed, ...) static int p3_##name(fmi3Instance fmu) { __VA_ARGS__ }
#define PROBES3(X)                                                                                                   \
  X(SetDebugLogging, S_ALL, return fmi3SetDebugLogging(fmu, fmi3False, 0, NULL);)                                  \
  X(Reset, S_ALL, return fmi3Reset(fmu);)                                                                          \
  X(EnterConfigurationMode, S_INSTANTIATED, return fmi3EnterConfigurationMode(fmu);)                               \
  X(ExitConfigurationMode, S_CONFIGURATION, return fmi3ExitConfigurationMode(fmu);)                                \
  X(EnterInitializationMode, S_INSTANTIATED, return fmi3EnterInitializationMode(fmu, 0, 0, 0, 0, 0);)              \
  X(ExitInitializationMode, S_INITIALIZATION, return fmi3ExitInitializationMode(fmu);)                             \
  X(Terminate, S_STEP, return fmi3Terminate(fmu);)                                                                  \
  X(DoStep, S_STEP, fmi3Boolean a, b, c; fmi3Float64 t;                                                             \
    return fmi3DoStep(fmu, 0, 0.005, 0, &a, &b, &c, &t);)                                                           \
  X(GetFloat64, S_CONFIGURATION | S_INITIALIZATION | S_STEP | S_TERMINATED,                                          \
    return fmi3GetFloat64(fmu, &vr_time, 1, f64_buf, 1);)                                                           \
  X(GetInt32, S_CONFIGURATION | S_INITIALIZATION | S_STEP | S_TERMINATED,                                            \
    return fmi3GetInt32(fmu, &vr_count, 1, i32_buf, 1);)                                                            \
  X(GetUInt32, S_CONFIGURATION | S_INITIALIZATION | S_STEP | S_TERMINATED,                                           \
    return fmi3GetUInt32(fmu, &vr_spikes0, 1, u32_buf, 1);)                                                         \
  X(GetUInt64, S_CONFIGURATION | S_INITIALIZATION | S_STEP | S_TERMINATED,                                           \
    return fmi3GetUInt64(fmu, &vr_seed, 1, u64_buf, 1);)                                                            \
  X(GetFloat32, S_CONFIGURATION | S_INITIALIZATION | S_STEP | S_TERMINATED,                                          \
    return fmi3GetFloat32(fmu, NULL, 0, NULL, 0);)                                                                  \
  X(GetBoolean, S_CONFIGURATION | S_INITIALIZATION | S_STEP | S_TERMINATED,                                          \
    return fmi3GetBoolean(fmu, NULL, 0, NULL, 0);)                                                                  \
  X(GetString, S_CONFIGURATION | S_INITIALIZATION | S_STEP | S_TERMINATED,                                           \
    return fmi3GetString(fmu, NULL, 0, NULL, 0);)                                                                   \
  X(GetBinary, S_CONFIGURATION | S_INITIALIZATION | S_STEP | S_TERMINATED,                                           \
    return fmi3GetBinary(fmu, NULL, 0, NULL, NULL, 0);)                                                             \
  X(SetFloat64, S_INSTANTIATED | S_CONFIGURATION | S_INITIALIZATION | S_STEP,                                        \
    return fmi3SetFloat64(fmu, NULL, 0, NULL, 0);)                                                                  \
  X(SetInt32, S_INSTANTIATED | S_CONFIGURATION | S_INITIALIZATION | S_STEP, fmi3Int32 zero = 0;                      \
    return fmi3SetInt32(fmu, &vr_count, 1, &zero, 1);)                                                              \
  X(SetUInt64, S_INSTANTIATED | S_CONFIGURATION | S_INITIALIZATION | S_STEP,                                         \
    return fmi3SetUInt64(fmu, NULL, 0, NULL, 0);)                                                                   \
  X(SetInt8, S_INSTANTIATED | S_CONFIGURATION | S_INITIALIZATION | S_STEP, return fmi3SetInt8(fmu, NULL, 0, NULL, 0);) \
  X(SetBinary, S_INSTANTIATED | S_CONFIGURATION | S_INITIALIZATION | S_STEP,                                         \
    return fmi3SetBinary(fmu, NULL, 0, NULL, NULL, 0);)                                                             \
  X(GetClock, S_CONFIGURATION | S_INITIALIZATION | S_STEP | S_TERMINATED, return fmi3GetClock(fmu, NULL, 0, NULL);)  \
  X(GetFMUState, S_ALL, fmi3FMUState st = NULL;                 \
    int r = fmi3GetFMUState(fmu, &st); fmi3FreeFMUState(fmu, &st); return r;)                                       \
  X(SetFMUState, S_ALL,                                                            \
    return fmi3SetFMUState(fmu, donor_state3);)                                                                     \
  X(FreeFMUState, S_ALL, fmi3FMUState st = NULL; return fmi3FreeFMUState(fmu, &st);)                                \
  X(SerializedFMUStateSize, S_ALL, size_t n;                    \
    return fmi3SerializedFMUStateSize(fmu, donor_state3, &n);)                                                      \
  X(SerializeFMUState, S_ALL, uint8_t *b = malloc(donor_size3); \
    int r = fmi3SerializeFMUState(fmu, donor_state3, b, donor_size3); free(b); return r;)                           \
  X(DeserializeFMUState, S_ALL, fmi3FMUState st = NULL;         \
    int r = fmi3DeserializeFMUState(fmu, donor_bytes3, donor_size3, &st); fmi3FreeFMUState(fmu, &st); return r;)    \
  X(EnterEventMode, 0, return fmi3EnterEventMode(fmu);)                                                             \
  X(EnterStepMode, 0, return fmi3EnterStepMode(fmu);)                                                               \
  X(EvaluateDiscreteStates, 0, return fmi3EvaluateDiscreteStates(fmu);)                                             \
  X(UpdateDiscreteStates, 0, fmi3Boolean a, b, c, d, e; fmi3Float64 t;                                              \
    return fmi3UpdateDiscreteStates(fmu, &a, &b, &c, &d, &e, &t);)                                                  \
  X(EnterContinuousTimeMode, 0, return fmi3EnterContinuousTimeMode(fmu);)                                           \
  X(CompletedIntegratorStep, 0, fmi3Boolean a, b; return fmi3CompletedIntegratorStep(fmu, 0, &a, &b);)              \
  X(SetTime, 0, return fmi3SetTime(fmu, 0);)                                                                        \
  X(SetContinuousStates, 0, return fmi3SetContinuousStates(fmu, f64_buf, 0);)                                       \
  X(GetContinuousStateDerivatives, 0, return fmi3GetContinuousStateDerivatives(fmu, f64_buf, 0);)                   \
  X(GetEventIndicators, 0, return fmi3GetEventIndicators(fmu, f64_buf, 0);)                                         \
  X(GetContinuousStates, 0, return fmi3GetContinuousStates(fmu, f64_buf, 0);)                                       \
  X(GetNominalsOfContinuousStates, 0, return fmi3GetNominalsOfContinuousStates(fmu, f64_buf, 0);)                   \
  X(GetNumberOfEventIndicators, 0, size_t n; return fmi3GetNumberOfEventIndicators(fmu, &n);)                       \
  X(GetNumberOfContinuousStates, 0, size_t n; return fmi3GetNumberOfContinuousStates(fmu, &n);)                     \
  X(GetOutputDerivatives, 0, fmi3Int32 o = 1; return fmi3GetOutputDerivatives(fmu, &vr_v, 1, &o, f64_buf, 1);)      \
  X(GetDirectionalDerivative, 0,                                                                                    \
    return fmi3GetDirectionalDerivative(fmu, &vr_v, 1, &vr_v, 1, f64_buf, 1, f64_buf, 1);)                          \
  X(GetAdjointDerivative, 0, return fmi3GetAdjointDerivative(fmu, &vr_v, 1, &vr_v, 1, f64_buf, 1, f64_buf, 1);)     \
  X(GetNumberOfVariableDependencies, 0, size_t n; return fmi3GetNumberOfVariableDependencies(fmu, vr_v, &n);)       \
  X(GetVariableDependencies, 0, return fmi3GetVariableDependencies(fmu, vr_v, NULL, NULL, NULL, NULL, 0);)          \
  X(ActivateModelPartition, 0, return fmi3ActivateModelPartition(fmu, 0, 0);)                                       \
  X(GetIntervalDecimal, 0, fmi3IntervalQualifier q; return fmi3GetIntervalDecimal(fmu, &vr_v, 1, f64_buf, &q);)     \
  X(GetIntervalFraction, 0, fmi3IntervalQualifier q;                                                                \
    return fmi3GetIntervalFraction(fmu, &vr_v, 1, u64_buf, u64_buf, &q);)                                           \
  X(GetShiftDecimal, 0, return fmi3GetShiftDecimal(fmu, &vr_v, 1, f64_buf);)                                        \
  X(GetShiftFraction, 0, return fmi3GetShiftFraction(fmu, &vr_v, 1, u64_buf, u64_buf);)                             \
  X(SetIntervalDecimal, 0, return fmi3SetIntervalDecimal(fmu, &vr_v, 1, f64_buf);)                                  \
  X(SetIntervalFraction, 0, return fmi3SetIntervalFraction(fmu, &vr_v, 1, u64_buf, u64_buf);)                       \
  X(SetShiftDecimal, 0, return fmi3SetShiftDecimal(fmu, &vr_v, 1, f64_buf);)                                        \
  X(SetShiftFraction, 0, return fmi3SetShiftFraction(fmu, &vr_v, 1, u64_buf, u64_buf);)
PROBES3(DEFINE_P3)
static const probe3 probes3[] = {PROBES3(P3)};

/* Brings a fresh instance into state s (one bit of S_*). */
static int reach3(fmi3Instance fmu, unsigned s) {
  fmi3Boolean a, b, c;
  fmi3Float64 t;
  if (s == S_INSTANTIATED) return 1;
  if (s == S_CONFIGURATION) return fmi3EnterConfigurationMode(fmu) == fmi3OK;
  if (fmi3EnterInitializationMode(fmu, 0, 0, 0, 0, 0) != fmi3OK) return 0;
  if (s == S_INITIALIZATION) return 1;
  if (fmi3ExitInitializationMode(fmu) != fmi3OK || fmi3DoStep(fmu, 0, 0.005, 0, &a, &b, &c, &t) != fmi3OK) return 0;
  return s == S_STEP || fmi3Terminate(fmu) == fmi3OK;
}

/* Forbidden: Error and a logStatusError message; allowed: no call-sequence refusal (and no crash). */
static int sweep3(void) {
  char token[GF_FMU_TOKEN_LEN];
  token_of(3, token);
  log_record log = {0};
  fmi3Instance donor = new3(&log, token);
  CHECK(donor && reach3(donor, S_STEP) && fmi3GetFMUState(donor, &donor_state3) == fmi3OK &&
            fmi3SerializedFMUStateSize(donor, donor_state3, &donor_size3) == fmi3OK,
        "donor state: %s", log.message);
  donor_bytes3 = malloc(donor_size3);
  CHECK(fmi3SerializeFMUState(donor, donor_state3, donor_bytes3, donor_size3) == fmi3OK, "donor bytes");
  int calls = 0;
  for (size_t p = 0; p < sizeof probes3 / sizeof probes3[0]; p++) {
    for (int k = 0; k < 5; k++) {
      unsigned s = 1u << k;
      fmi3Instance fmu = new3(&log, token);
      CHECK(fmu && reach3(fmu, s), "reach %s: %s", state_names[k], log.message);
      int before = log.count;
      int status = probes3[p].call(fmu);
      calls++;
      int sequence_refusal = log.count > before && strstr(log.message, "illegal call sequence") != NULL;
      if (probes3[p].allowed & s) {
        CHECK(!sequence_refusal, "fmi3%s refused in %s: %s", probes3[p].name, state_names[k], log.message);
      } else {
        const char *expected = probes3[p].allowed ? "illegal call sequence" : "not supported";
        CHECK(status == fmi3Error && log.count > before && !strcmp(log.category, GF_FMU_LOG_ERROR) &&
                  strstr(log.message, expected),
              "fmi3%s in %s: status %d, log \"%s\" (expected Error, \"%s\")", probes3[p].name, state_names[k], status,
              log.count > before ? log.message : "(none)", expected);
      }
      fmi3FreeInstance(fmu);
    }
  }
  fmi3FreeFMUState(donor, &donor_state3);
  fmi3FreeInstance(donor);
  free(donor_bytes3);
  return calls;
}

typedef struct probe2 {
  const char *name;
  unsigned allowed;
  int (*call)(fmi2Component);
} probe2;

static const fmi2ValueReference vr2_count = 2, vr2_v = 10;
#define P2(name, allowed, ...) {#name, allowed, p2_##name},
#define DEFINE_P2(name, allowed, ...) static int p2_##name(fmi2Component fmu) { __VA_ARGS__ }
#define PROBES2(X)                                                                                                   \
  X(SetDebugLogging, S_ALL, return fmi2SetDebugLogging(fmu, fmi2False, 0, NULL);)                                  \
  X(Reset, S_ALL, return fmi2Reset(fmu);)                                                                          \
  X(SetupExperiment, S_INSTANTIATED, return fmi2SetupExperiment(fmu, 0, 0, 0, 0, 0);)                              \
  X(EnterInitializationMode, S_INSTANTIATED, return fmi2EnterInitializationMode(fmu);)                             \
  X(ExitInitializationMode, S_INITIALIZATION, return fmi2ExitInitializationMode(fmu);)                             \
  X(Terminate, S_STEP, return fmi2Terminate(fmu);)                                                                  \
  X(DoStep, S_STEP, return fmi2DoStep(fmu, 0, 0.005, 0);)                                                           \
  X(GetReal, S_INITIALIZATION | S_STEP | S_TERMINATED, return fmi2GetReal(fmu, &vr2_v, 1, f64_buf);)               \
  X(GetInteger, S_INITIALIZATION | S_STEP | S_TERMINATED, return fmi2GetInteger(fmu, &vr2_count, 1, i32_buf);)     \
  X(GetBoolean, S_INITIALIZATION | S_STEP | S_TERMINATED, return fmi2GetBoolean(fmu, NULL, 0, i32_buf);)           \
  X(GetString, S_INITIALIZATION | S_STEP | S_TERMINATED, fmi2String str[1]; return fmi2GetString(fmu, NULL, 0, str);) \
  X(SetReal, S_INSTANTIATED | S_INITIALIZATION | S_STEP, return fmi2SetReal(fmu, NULL, 0, f64_buf);)               \
  X(SetInteger, S_INSTANTIATED | S_INITIALIZATION | S_STEP, fmi2Integer zero = 0;                                  \
    return fmi2SetInteger(fmu, &vr2_count, 1, &zero);)                                                              \
  X(SetBoolean, S_INSTANTIATED | S_INITIALIZATION | S_STEP, return fmi2SetBoolean(fmu, NULL, 0, i32_buf);)         \
  X(SetString, S_INSTANTIATED | S_INITIALIZATION | S_STEP, fmi2String str[1] = {""};                               \
    return fmi2SetString(fmu, NULL, 0, str);)                                                                       \
  X(GetFMUstate, S_ALL, fmi2FMUstate st = NULL;                 \
    int r = fmi2GetFMUstate(fmu, &st); fmi2FreeFMUstate(fmu, &st); return r;)                                       \
  X(SetFMUstate, S_ALL, return fmi2SetFMUstate(fmu, donor_state2);)              \
  X(FreeFMUstate, S_ALL, fmi2FMUstate st = NULL; return fmi2FreeFMUstate(fmu, &st);)                                \
  X(SerializedFMUstateSize, S_ALL, size_t n;                    \
    return fmi2SerializedFMUstateSize(fmu, donor_state2, &n);)                                                      \
  X(SerializeFMUstate, S_ALL, fmi2Byte *b = malloc(donor_size2); \
    int r = fmi2SerializeFMUstate(fmu, donor_state2, b, donor_size2); free(b); return r;)                           \
  X(DeSerializeFMUstate, S_ALL, fmi2FMUstate st = NULL;         \
    int r = fmi2DeSerializeFMUstate(fmu, (const fmi2Byte *)donor_bytes2, donor_size2, &st);                         \
    fmi2FreeFMUstate(fmu, &st); return r;)                                                                          \
  X(GetStatus, S_STEP | S_TERMINATED, fmi2Status v; return fmi2GetStatus(fmu, fmi2DoStepStatus, &v);)              \
  X(GetRealStatus, S_STEP | S_TERMINATED, fmi2Real v; return fmi2GetRealStatus(fmu, fmi2LastSuccessfulTime, &v);)   \
  X(GetBooleanStatus, S_STEP | S_TERMINATED, fmi2Boolean v; return fmi2GetBooleanStatus(fmu, fmi2Terminated, &v);)  \
  X(GetStringStatus, S_STEP | S_TERMINATED, fmi2String v; return fmi2GetStringStatus(fmu, fmi2PendingStatus, &v);)  \
  X(CancelStep, 0, return fmi2CancelStep(fmu);)                                                                     \
  X(SetRealInputDerivatives, 0, fmi2Integer o = 1; return fmi2SetRealInputDerivatives(fmu, &vr2_v, 1, &o, f64_buf);) \
  X(GetRealOutputDerivatives, 0, fmi2Integer o = 1;                                                                 \
    return fmi2GetRealOutputDerivatives(fmu, &vr2_v, 1, &o, f64_buf);)                                              \
  X(GetDirectionalDerivative, 0,                                                                                    \
    return fmi2GetDirectionalDerivative(fmu, &vr2_v, 1, &vr2_v, 1, f64_buf, f64_buf);)                              \
  X(EnterEventMode, 0, return fmi2EnterEventMode(fmu);)                                                             \
  X(NewDiscreteStates, 0, fmi2EventInfo info; return fmi2NewDiscreteStates(fmu, &info);)                            \
  X(EnterContinuousTimeMode, 0, return fmi2EnterContinuousTimeMode(fmu);)                                           \
  X(CompletedIntegratorStep, 0, fmi2Boolean a, b; return fmi2CompletedIntegratorStep(fmu, 0, &a, &b);)              \
  X(SetTime, 0, return fmi2SetTime(fmu, 0);)                                                                        \
  X(SetContinuousStates, 0, return fmi2SetContinuousStates(fmu, f64_buf, 0);)                                       \
  X(GetDerivatives, 0, return fmi2GetDerivatives(fmu, f64_buf, 0);)                                                 \
  X(GetEventIndicators, 0, return fmi2GetEventIndicators(fmu, f64_buf, 0);)                                         \
  X(GetContinuousStates, 0, return fmi2GetContinuousStates(fmu, f64_buf, 0);)                                       \
  X(GetNominalsOfContinuousStates, 0, return fmi2GetNominalsOfContinuousStates(fmu, f64_buf, 0);)
PROBES2(DEFINE_P2)
static const probe2 probes2[] = {PROBES2(P2)};

static int reach2(fmi2Component fmu, unsigned s) {
  if (s == S_INSTANTIATED) return 1;
  if (fmi2SetupExperiment(fmu, 0, 0, 0, 0, 0) != fmi2OK || fmi2EnterInitializationMode(fmu) != fmi2OK) return 0;
  if (s == S_INITIALIZATION) return 1;
  if (fmi2ExitInitializationMode(fmu) != fmi2OK || fmi2DoStep(fmu, 0, 0.005, 0) != fmi2OK) return 0;
  return s == S_STEP || fmi2Terminate(fmu) == fmi2OK;
}

static int sweep2(void) {
  char token[GF_FMU_TOKEN_LEN];
  token_of(2, token);
  log_record log = {0};
  fmi2CallbackFunctions cb = {logger2, calloc, free, NULL, &log};
  fmi2Component donor = fmi2Instantiate("donor", fmi2CoSimulation, token, NULL, &cb, 0, 0);
  CHECK(donor && reach2(donor, S_STEP) && fmi2GetFMUstate(donor, &donor_state2) == fmi2OK &&
            fmi2SerializedFMUstateSize(donor, donor_state2, &donor_size2) == fmi2OK,
        "donor state: %s", log.message);
  donor_bytes2 = malloc(donor_size2);
  CHECK(fmi2SerializeFMUstate(donor, donor_state2, (fmi2Byte *)donor_bytes2, donor_size2) == fmi2OK, "donor bytes");
  int calls = 0;
  for (size_t p = 0; p < sizeof probes2 / sizeof probes2[0]; p++) {
    for (int k = 0; k < 5; k++) {
      unsigned s = 1u << k;
      if (s == S_CONFIGURATION) continue; /* FMI 2.0 has no Configuration Mode */
      fmi2Component fmu = fmi2Instantiate("sweep", fmi2CoSimulation, token, NULL, &cb, 0, 0);
      CHECK(fmu && reach2(fmu, s), "reach %s: %s", state_names[k], log.message);
      int before = log.count;
      int status = probes2[p].call(fmu);
      calls++;
      int sequence_refusal = log.count > before && strstr(log.message, "illegal call sequence") != NULL;
      if (probes2[p].allowed & s) {
        CHECK(!sequence_refusal, "fmi2%s refused in %s: %s", probes2[p].name, state_names[k], log.message);
      } else {
        const char *expected = probes2[p].allowed ? "illegal call sequence" : "not supported";
        CHECK(status == fmi2Error && log.count > before && !strcmp(log.category, GF_FMU_LOG_ERROR) &&
                  strstr(log.message, expected),
              "fmi2%s in %s: status %d, log \"%s\" (expected Error, \"%s\")", probes2[p].name, state_names[k], status,
              log.count > before ? log.message : "(none)", expected);
      }
      fmi2FreeInstance(fmu);
    }
  }
  fmi2FreeFMUstate(donor, &donor_state2);
  fmi2FreeInstance(donor);
  free(donor_bytes2);
  return calls;
}

static void misuse3(void) {
  char token[GF_FMU_TOKEN_LEN];
  token_of(3, token);
  log_record log = {0};
  fmi3Boolean b1, b2, b3;
  fmi3Float64 last, f64 = 0;
  fmi3Int32 i32 = 0;
  fmi3UInt64 u64 = 0;
  fmi3FMUState state = NULL;
  size_t size = 0;
  uint8_t bytes[64] = {0};
  const fmi3ValueReference vr_v = 10, vr_network = 20, vr_capacity = 1, vr_unknown = 9999, vr_param = GF_FMU_VR_PARAMS;

  /* instantiation refusals */
  CHECK(new3(&log, "{00000000-0000-0000-0000-000000000000}") == NULL && strstr(log.message, "wrong instantiationToken"),
        "wrong token accepted or not logged: %s", log.message);
  CHECK(fmi3InstantiateCoSimulation(NULL, token, NULL, 0, 0, 0, 0, NULL, 0, &log, logger3, NULL) == NULL &&
            strstr(log.message, "must not be NULL"),
        "NULL instanceName accepted: %s", log.message);
  CHECK(fmi3InstantiateCoSimulation("x", token, NULL, 0, 0, fmi3True, 0, NULL, 0, &log, logger3, NULL) == NULL &&
            strstr(log.message, "Event Mode"),
        "eventModeUsed accepted: %s", log.message);
  CHECK(fmi3InstantiateModelExchange("x", token, NULL, 0, 0, &log, logger3) == NULL && strstr(log.message, "co-simulation"),
        "model exchange accepted: %s", log.message);
  CHECK(fmi3InstantiateScheduledExecution("x", token, NULL, 0, 0, &log, logger3, NULL, NULL, NULL) == NULL,
        "scheduled execution accepted");
  CHECK(fmi3InstantiateCoSimulation("x", "bad", NULL, 0, 0, 0, 0, NULL, 0, NULL, NULL, NULL) == NULL,
        "wrong token accepted without logger");

  /* NULL instance: every function answers Error without touching anything */
  CHECK(fmi3DoStep(NULL, 0, 0.005, 0, &b1, &b2, &b3, &last) == fmi3Error, "DoStep(NULL)");
  CHECK(fmi3GetFloat64(NULL, &vr_v, 1, &f64, 1) == fmi3Error, "GetFloat64(NULL)");
  CHECK(fmi3SetInt32(NULL, &vr_network, 1, &i32, 1) == fmi3Error, "SetInt32(NULL)");
  CHECK(fmi3EnterInitializationMode(NULL, 0, 0, 0, 0, 0) == fmi3Error, "EnterInitializationMode(NULL)");
  CHECK(fmi3GetFMUState(NULL, &state) == fmi3Error, "GetFMUState(NULL)");
  CHECK(fmi3Reset(NULL) == fmi3Error && fmi3Terminate(NULL) == fmi3Error, "Reset/Terminate(NULL)");
  CHECK(fmi3SetDebugLogging(NULL, 1, 0, NULL) == fmi3Error, "SetDebugLogging(NULL)");
  fmi3FreeInstance(NULL);

  fmi3Instance fmu = new3(&log, token);
  CHECK(fmu != NULL, "instantiation with the right token failed: %s", log.message);
  if (!fmu) return;

  /* Instantiated: forbidden calls */
  REFUSED(log, fmi3ExitInitializationMode(fmu), "illegal call sequence");
  REFUSED(log, fmi3DoStep(fmu, 0, 0.005, 0, &b1, &b2, &b3, &last), "illegal call sequence");
  REFUSED(log, fmi3Terminate(fmu), "illegal call sequence");
  REFUSED(log, fmi3GetFloat64(fmu, &vr_v, 1, &f64, 1), "illegal call sequence");
  REFUSED(log, fmi3ExitConfigurationMode(fmu), "illegal call sequence");
  REFUSED(log, fmi3SetUInt64(fmu, &vr_capacity, 1, &u64, 1), "Configuration Mode");
  /* values: out of range, wrong type, unknown reference, wrong sizes, NULLs */
  i32 = 2;
  REFUSED(log, fmi3SetInt32(fmu, &vr_network, 1, &i32, 1), "network = 2 is out of range");
  f64 = gf_param(0)->max * 2 + 1;
  {
    char expected[96];
    snprintf(expected, sizeof expected, "%s = ", gf_param(0)->name);
    if (gf_param(0)->is_integer) {
      i32 = (fmi3Int32)f64;
      REFUSED(log, fmi3SetInt32(fmu, &vr_param, 1, &i32, 1), expected);
    } else {
      REFUSED(log, fmi3SetFloat64(fmu, &vr_param, 1, &f64, 1), expected);
    }
  }
  REFUSED(log, fmi3SetFloat64(fmu, &vr_network, 1, &f64, 1), "is of type Int32");
  REFUSED(log, fmi3SetInt32(fmu, &vr_unknown, 1, &i32, 1), "unknown value reference 9999");
  REFUSED(log, fmi3SetFloat32(fmu, &vr_network, 1, (const fmi3Float32 *)&f64, 1), "no Float32 variables");
  REFUSED(log, fmi3SetBoolean(fmu, &vr_network, 1, (const fmi3Boolean *)&i32, 1), "no Boolean variables");
  REFUSED(log, fmi3SetInt32(fmu, &vr_network, 1, &i32, 2), "nValues = 2");
  REFUSED(log, fmi3SetInt32(fmu, &VR_X, 1, &i32, 1), "nValues = 1, but the value references address 1000");
  REFUSED(log, fmi3SetInt32(fmu, NULL, 1, &i32, 1), "valueReferences = NULL");
  REFUSED(log, fmi3SetInt32(fmu, &vr_network, 1, NULL, 1), "values = NULL");
  i32 = 1001;
  REFUSED(log, fmi3SetInt32(fmu, &VR_COUNT, 1, &i32, 1), "exceeds events.capacity = 1000");
  REFUSED(log, fmi3SetDebugLogging(fmu, 1, 1, NULL), "categories = NULL");
  {
    const fmi3String unknown[1] = {"logEverything"};
    REFUSED(log, fmi3SetDebugLogging(fmu, 1, 1, unknown), "unknown log category");
  }

  /* Configuration Mode */
  CHECK(fmi3EnterConfigurationMode(fmu) == fmi3OK, "EnterConfigurationMode");
  REFUSED(log, fmi3EnterInitializationMode(fmu, 0, 0, 0, 0, 0), "illegal call sequence");
  REFUSED(log, fmi3DoStep(fmu, 0, 0.005, 0, &b1, &b2, &b3, &last), "illegal call sequence");
  i32 = 1;
  REFUSED(log, fmi3SetInt32(fmu, &vr_network, 1, &i32, 1), "fixed");
  u64 = 0;
  REFUSED(log, fmi3SetUInt64(fmu, &vr_capacity, 1, &u64, 1), "events.capacity = 0 is out of range");
  u64 = 500;
  CHECK(fmi3SetUInt64(fmu, &vr_capacity, 1, &u64, 1) == fmi3OK, "set capacity 500");
  CHECK(fmi3ExitConfigurationMode(fmu) == fmi3OK, "ExitConfigurationMode");
  {
    static fmi3Int32 values[1000];
    REFUSED(log, fmi3SetInt32(fmu, &VR_X, 1, values, 1000), "address 500 values");
    CHECK(fmi3SetInt32(fmu, &VR_X, 1, values, 500) == fmi3OK, "set 500 x values after capacity 500");
  }

  /* Initialization Mode */
  REFUSED(log, fmi3EnterInitializationMode(fmu, 0, 0, 1.0, 1, 0.5), "before startTime");
  CHECK(fmi3EnterInitializationMode(fmu, 0, 0, 0, 0, 0) == fmi3OK, "EnterInitializationMode");
  REFUSED(log, fmi3EnterInitializationMode(fmu, 0, 0, 0, 0, 0), "illegal call sequence");
  REFUSED(log, fmi3EnterConfigurationMode(fmu), "illegal call sequence");
  REFUSED(log, fmi3DoStep(fmu, 0, 0.005, 0, &b1, &b2, &b3, &last), "illegal call sequence");
  CHECK(fmi3GetFloat64(fmu, &vr_v, 1, &f64, 1) == fmi3OK, "output readable in Initialization Mode: %s", log.message);
  CHECK(fmi3ExitInitializationMode(fmu) == fmi3OK, "ExitInitializationMode: %s", log.message);

  /* Step Mode */
  REFUSED(log, fmi3ExitInitializationMode(fmu), "illegal call sequence");
  REFUSED(log, fmi3EnterConfigurationMode(fmu), "illegal call sequence");
  i32 = 0;
  REFUSED(log, fmi3SetInt32(fmu, &vr_network, 1, &i32, 1), "is fixed");
  REFUSED(log, fmi3SetFloat64(fmu, &vr_v, 1, &f64, 1), "output");
  REFUSED(log, fmi3GetInt32(fmu, &vr_v, 1, &i32, 1), "is of type Float64");
  REFUSED(log, fmi3GetFloat64(fmu, &vr_unknown, 1, &f64, 1), "unknown value reference");
  REFUSED(log, fmi3GetFloat64(fmu, &vr_v, 1, &f64, 0), "nValues = 0");
  REFUSED(log, fmi3GetFloat64(fmu, &vr_v, 1, NULL, 1), "values = NULL");
  REFUSED(log, fmi3DoStep(fmu, 0.001, 0.005, 0, &b1, &b2, &b3, &last), "differs from the FMU time");
  REFUSED(log, fmi3DoStep(fmu, 0, 0, 0, &b1, &b2, &b3, &last), "at least 1 us");
  REFUSED(log, fmi3DoStep(fmu, 0, -0.005, 0, &b1, &b2, &b3, &last), "at least 1 us");
  REFUSED(log, fmi3DoStep(fmu, 0, 0.005, 0, NULL, &b2, &b3, &last), "must not be NULL");
  {
    fmi3Int32 one = 1, t_out = 5000, x_bad = 500, zero = 0;
    CHECK(fmi3SetInt32(fmu, &VR_COUNT, 1, &one, 1) == fmi3OK, "count 1");
    static fmi3Int32 t_values[500];
    t_values[0] = t_out;
    CHECK(fmi3SetInt32(fmu, &VR_T, 1, t_values, 500) == fmi3OK, "t_us");
    REFUSED(log, fmi3DoStep(fmu, 0, 0.005, 0, &b1, &b2, &b3, &last), "events.t_us[1] = 5000 us is outside");
    t_values[0] = 0;
    static fmi3Int32 x_values[500];
    x_values[0] = x_bad;
    CHECK(fmi3SetInt32(fmu, &VR_T, 1, t_values, 500) == fmi3OK && fmi3SetInt32(fmu, &VR_X, 1, x_values, 500) == fmi3OK,
          "set x");
    REFUSED(log, fmi3DoStep(fmu, 0, 0.005, 0, &b1, &b2, &b3, &last), "rejected");
    static fmi3Int32 p_values[500];
    p_values[0] = 2;
    REFUSED(log, fmi3SetInt32(fmu, &VR_POL, 1, p_values, 500), "events.polarity[1] = 2 is out of range");
    x_values[0] = 10;
    CHECK(fmi3SetInt32(fmu, &VR_X, 1, x_values, 500) == fmi3OK, "x back in range");
    CHECK(fmi3DoStep(fmu, 0, 0.005, 0, &b1, &b2, &b3, &last) == fmi3OK && last == 0.005, "a valid step: %s", log.message);
    CHECK(fmi3GetInt32(fmu, &VR_COUNT, 1, &zero, 1) == fmi3OK && zero == 0, "events.count is reset by doStep (got %d)",
          (int)zero);
  }
  /* functions of other interfaces and features */
  REFUSED(log, fmi3EnterEventMode(fmu), "not supported");
  REFUSED(log, fmi3EnterStepMode(fmu), "not supported");
  REFUSED(log, fmi3UpdateDiscreteStates(fmu, &b1, &b2, &b3, &b1, &b2, &last), "not supported");
  REFUSED(log, fmi3EvaluateDiscreteStates(fmu), "not supported");
  REFUSED(log, fmi3EnterContinuousTimeMode(fmu), "not supported");
  REFUSED(log, fmi3SetTime(fmu, 1.0), "not supported");
  REFUSED(log, fmi3GetContinuousStates(fmu, &f64, 1), "not supported");
  REFUSED(log, fmi3GetOutputDerivatives(fmu, &vr_v, 1, &i32, &f64, 1), "not supported");
  REFUSED(log, fmi3GetDirectionalDerivative(fmu, &vr_v, 1, &vr_v, 1, &f64, 1, &f64, 1), "not supported");
  REFUSED(log, fmi3GetAdjointDerivative(fmu, &vr_v, 1, &vr_v, 1, &f64, 1, &f64, 1), "not supported");
  REFUSED(log, fmi3GetNumberOfVariableDependencies(fmu, vr_v, &size), "not supported");
  REFUSED(log, fmi3ActivateModelPartition(fmu, 0, 0), "not supported");
  REFUSED(log, fmi3GetClock(fmu, &vr_v, 1, &b1), "no Clock variables");
  REFUSED(log, fmi3GetIntervalDecimal(fmu, &vr_v, 1, &f64, NULL), "not supported");
  {
    size_t sizes[1];
    fmi3Binary bin[1];
    REFUSED(log, fmi3GetBinary(fmu, &vr_v, 1, sizes, bin, 1), "no Binary variables");
    fmi3String str[1];
    REFUSED(log, fmi3GetString(fmu, &vr_v, 1, str, 1), "no String variables");
  }
  /* FMU state misuse */
  REFUSED(log, fmi3GetFMUState(fmu, NULL), "FMUState = NULL");
  REFUSED(log, fmi3SetFMUState(fmu, NULL), "FMUState = NULL");
  REFUSED(log, fmi3FreeFMUState(fmu, NULL), "FMUState = NULL");
  CHECK(fmi3GetFMUState(fmu, &state) == fmi3OK && fmi3SerializedFMUStateSize(fmu, state, &size) == fmi3OK,
        "GetFMUState");
  REFUSED(log, fmi3SerializeFMUState(fmu, state, bytes, sizeof bytes), "but the state has");
  REFUSED(log, fmi3SerializeFMUState(fmu, state, NULL, size), "must not be NULL");
  REFUSED(log, fmi3DeserializeFMUState(fmu, bytes, sizeof bytes, &state), "not a GapFinderSNN state");
  {
    uint8_t *good = malloc(size);
    CHECK(good && fmi3SerializeFMUState(fmu, state, good, size) == fmi3OK, "SerializeFMUState");
    REFUSED(log, fmi3DeserializeFMUState(fmu, good, size - 1, &state), "serialized FMU state");
    good[7] = 99; /* format byte */
    REFUSED(log, fmi3DeserializeFMUState(fmu, good, size, &state), "format 99");
    free(good);
  }
  CHECK(fmi3FreeFMUState(fmu, &state) == fmi3OK && state == NULL, "FreeFMUState");

  /* Terminated */
  CHECK(fmi3Terminate(fmu) == fmi3OK, "Terminate");
  REFUSED(log, fmi3Terminate(fmu), "illegal call sequence");
  REFUSED(log, fmi3DoStep(fmu, 0.005, 0.005, 0, &b1, &b2, &b3, &last), "illegal call sequence");
  REFUSED(log, fmi3SetInt32(fmu, &VR_COUNT, 1, &i32, 1), "illegal call sequence");
  CHECK(fmi3GetFloat64(fmu, &vr_v, 1, &f64, 1) == fmi3OK, "outputs readable after Terminate");
  CHECK(fmi3Reset(fmu) == fmi3OK, "Reset");
  REFUSED(log, fmi3DoStep(fmu, 0, 0.005, 0, &b1, &b2, &b3, &last), "illegal call sequence");
  CHECK(init3(fmu, 7), "initialization after Reset: %s", log.message);
  fmi3FreeInstance(fmu);
  int calls = sweep3();
  printf("%s misuse3 (%d checks, %d calls in the state sweep)\n", failures ? "FAIL" : "PASS", checks, calls);
}

/* ---- FMI 2.0 ------------------------------------------------------------------------------------------------ */

static fmi2CallbackFunctions callbacks2(log_record *log) {
  fmi2CallbackFunctions c = {logger2, calloc, free, NULL, log};
  return c;
}

static int init2(fmi2Component fmu, int seed) {
  fmi2ValueReference vr_seed = 23;
  fmi2Integer s = seed;
  return fmi2SetupExperiment(fmu, 0, 0, 0, 0, 0) == fmi2OK && fmi2EnterInitializationMode(fmu) == fmi2OK &&
         fmi2SetInteger(fmu, &vr_seed, 1, &s) == fmi2OK && fmi2ExitInitializationMode(fmu) == fmi2OK;
}

static int step2(fmi2Component fmu, double t, double h, const step_events *e, outputs *out) {
  static fmi2ValueReference vrs[4 * 400];
  static fmi2Integer values[4 * 400];
  const int32_t *fields[4] = {e->x, e->y, e->polarity, e->t_us};
  for (int f = 0; f < 4; f++)
    for (int k = 0; k < e->count; k++) {
      vrs[f * e->count + k] = GF_FMU_VR_FMI2_EVENTS + (fmi2ValueReference)(f * GF_FMU_FMI2_CAPACITY + k);
      values[f * e->count + k] = fields[f][k];
    }
  fmi2ValueReference vr_count = VR_COUNT;
  if (fmi2SetInteger(fmu, &vr_count, 1, &e->count) != fmi2OK) return 0;
  if (fmi2SetInteger(fmu, vrs, 4 * (size_t)e->count, values) != fmi2OK) return 0;
  if (fmi2DoStep(fmu, t, h, fmi2True) != fmi2OK) return 0;
  fmi2ValueReference spike_vrs[GF_FMU_POPULATION_COUNT];
  for (int p = 0; p < GF_FMU_POPULATION_COUNT; p++) spike_vrs[p] = GF_FMU_VR_SPIKES + (fmi2ValueReference)p;
  fmi2Integer spikes[GF_FMU_POPULATION_COUNT];
  memset(out, 0, sizeof *out);
  int ok = fmi2GetReal(fmu, VR_F64_OUT, 3, out->f) == fmi2OK && fmi2GetInteger(fmu, VR_I32_OUT, 2, out->i) == fmi2OK &&
           fmi2GetInteger(fmu, spike_vrs, GF_FMU_POPULATION_COUNT, spikes) == fmi2OK;
  for (int p = 0; p < GF_FMU_POPULATION_COUNT; p++) out->spikes[p] = (uint32_t)spikes[p];
  return ok;
}

static void misuse2(void) {
  char token[GF_FMU_TOKEN_LEN];
  token_of(2, token);
  log_record log = {0};
  fmi2CallbackFunctions cb = callbacks2(&log);
  fmi2Real r = 0;
  fmi2Integer i = 0;
  fmi2FMUstate state = NULL;
  size_t size = 0;
  const fmi2ValueReference vr_v = 10, vr_network = 20, vr_unknown = 9999, vr_polarity1 = GF_FMU_VR_FMI2_EVENTS + 2 * GF_FMU_FMI2_CAPACITY,
                           vr_array3 = 3, vr_capacity = 1;
  int before = failures;

  CHECK(fmi2Instantiate("t", fmi2CoSimulation, "{bad}", NULL, &cb, 0, 0) == NULL && strstr(log.message, "wrong GUID"),
        "wrong GUID accepted: %s", log.message);
  CHECK(fmi2Instantiate("t", fmi2ModelExchange, token, NULL, &cb, 0, 0) == NULL && strstr(log.message, "co-simulation"),
        "model exchange accepted");
  CHECK(fmi2Instantiate(NULL, fmi2CoSimulation, token, NULL, &cb, 0, 0) == NULL, "NULL name accepted");
  CHECK(fmi2Instantiate("t", fmi2CoSimulation, token, NULL, NULL, 0, 0) == NULL, "NULL callbacks accepted");
  CHECK(fmi2DoStep(NULL, 0, 0.005, 0) == fmi2Error && fmi2GetReal(NULL, &vr_v, 1, &r) == fmi2Error &&
            fmi2SetupExperiment(NULL, 0, 0, 0, 0, 0) == fmi2Error && fmi2Reset(NULL) == fmi2Error,
        "NULL component");
  fmi2FreeInstance(NULL);

  fmi2Component fmu = fmi2Instantiate("t", fmi2CoSimulation, token, NULL, &cb, 0, 0);
  CHECK(fmu != NULL, "instantiation failed: %s", log.message);
  if (!fmu) return;
  REFUSED(log, fmi2ExitInitializationMode(fmu), "illegal call sequence");
  REFUSED(log, fmi2DoStep(fmu, 0, 0.005, 0), "illegal call sequence");
  REFUSED(log, fmi2GetReal(fmu, &vr_v, 1, &r), "illegal call sequence");
  i = 5;
  REFUSED(log, fmi2SetInteger(fmu, &vr_network, 1, &i), "network = 5 is out of range");
  REFUSED(log, fmi2SetReal(fmu, &vr_network, 1, &r), "is of type Integer");
  REFUSED(log, fmi2SetInteger(fmu, &vr_unknown, 1, &i), "unknown value reference 9999");
  REFUSED(log, fmi2SetInteger(fmu, &vr_array3, 1, &i), "unknown value reference 3");
  REFUSED(log, fmi2SetInteger(fmu, &vr_capacity, 1, &i), "unknown value reference 1");
  REFUSED(log, fmi2SetInteger(fmu, NULL, 1, &i), "vr = NULL");
  REFUSED(log, fmi2SetInteger(fmu, &vr_network, 1, NULL), "value = NULL");
  REFUSED(log, fmi2SetBoolean(fmu, &vr_network, 1, &i), "no Boolean variables");
  i = 1001;
  REFUSED(log, fmi2SetInteger(fmu, &VR_COUNT, 1, &i), "events.count = 1001 is out of range");
  CHECK(init2(fmu, 3), "initialization: %s", log.message);
  REFUSED(log, fmi2EnterInitializationMode(fmu), "illegal call sequence");
  REFUSED(log, fmi2SetupExperiment(fmu, 0, 0, 0, 0, 0), "illegal call sequence");
  i = 0;
  REFUSED(log, fmi2SetInteger(fmu, &vr_network, 1, &i), "is fixed");
  REFUSED(log, fmi2SetReal(fmu, &vr_v, 1, &r), "output");
  REFUSED(log, fmi2DoStep(fmu, 0.5, 0.005, 0), "differs from the FMU time");
  i = 2;
  REFUSED(log, fmi2SetInteger(fmu, &vr_polarity1, 1, &i), "events.polarity[1] = 2 is out of range");
  REFUSED(log, fmi2EnterEventMode(fmu), "not supported");
  REFUSED(log, fmi2NewDiscreteStates(fmu, NULL), "not supported");
  REFUSED(log, fmi2GetDerivatives(fmu, &r, 1), "not supported");
  REFUSED(log, fmi2SetRealInputDerivatives(fmu, &vr_v, 1, &i, &r), "not supported");
  REFUSED(log, fmi2GetRealOutputDerivatives(fmu, &vr_v, 1, &i, &r), "not supported");
  REFUSED(log, fmi2GetDirectionalDerivative(fmu, &vr_v, 1, &vr_v, 1, &r, &r), "not supported");
  REFUSED(log, fmi2CancelStep(fmu), "not supported");
  REFUSED(log, fmi2GetIntegerStatus(fmu, fmi2DoStepStatus, &i), "no Integer status");
  REFUSED(log, fmi2GetRealStatus(fmu, fmi2LastSuccessfulTime, NULL), "value = NULL");
  REFUSED(log, fmi2GetFMUstate(fmu, NULL), "FMUstate = NULL");
  CHECK(fmi2GetFMUstate(fmu, &state) == fmi2OK && fmi2SerializedFMUstateSize(fmu, state, &size) == fmi2OK, "state");
  {
    fmi2Byte small[16] = {0};
    REFUSED(log, fmi2SerializeFMUstate(fmu, state, small, sizeof small), "but the state has");
    REFUSED(log, fmi2DeSerializeFMUstate(fmu, small, sizeof small, &state), "not a GapFinderSNN state");
  }
  CHECK(fmi2FreeFMUstate(fmu, &state) == fmi2OK && state == NULL, "FreeFMUstate");
  CHECK(fmi2DoStep(fmu, 0, 0.005, 0) == fmi2OK, "a valid step: %s", log.message);
  CHECK(fmi2GetRealStatus(fmu, fmi2LastSuccessfulTime, &r) == fmi2OK && r == 0.005, "last successful time %g", r);
  CHECK(fmi2Terminate(fmu) == fmi2OK, "Terminate");
  REFUSED(log, fmi2DoStep(fmu, 0.005, 0.005, 0), "illegal call sequence");
  fmi2FreeInstance(fmu);
  int calls = sweep2();
  printf("%s misuse2 (%d calls in the state sweep)\n", failures > before ? "FAIL" : "PASS", calls);
}

/* ---- FMU state continuations ------------------------------------------------------------------------------- */

enum { HALF = 20 };
static const double H = 0.005;

static int same(const outputs *a, const outputs *b, int n) { return memcmp(a, b, sizeof *a * (size_t)n) == 0; }

static int active(const outputs *o, int n) {
  for (int k = 0; k < n; k++)
    for (int p = 0; p < GF_FMU_POPULATION_COUNT; p++)
      if (o[k].spikes[p]) return 1;
  return 0;
}

static void state3(void) {
  char token[GF_FMU_TOKEN_LEN];
  token_of(3, token);
  log_record log = {0};
  int before = failures;
  static outputs first[HALF], again[HALF], restored[HALF];
  step_events e;
  fmi3Instance a = new3(&log, token);
  CHECK(a && init3(a, 11), "init: %s", log.message);
  if (!a) return;
  outputs o;
  for (int k = 0; k < HALF; k++) {
    make_events(&e, k, 0, 5000);
    CHECK(step3(a, k * H, H, &e, &o), "step %d: %s", k, log.message);
  }
  fmi3FMUState s = NULL;
  CHECK(fmi3GetFMUState(a, &s) == fmi3OK, "GetFMUState: %s", log.message);
  for (int k = HALF; k < 2 * HALF; k++) {
    make_events(&e, k, 0, 5000);
    CHECK(step3(a, k * H, H, &e, &first[k - HALF]), "step %d", k);
  }
  CHECK(fmi3SetFMUState(a, s) == fmi3OK, "SetFMUState: %s", log.message);
  for (int k = HALF; k < 2 * HALF; k++) {
    make_events(&e, k, 0, 5000);
    CHECK(step3(a, k * H, H, &e, &again[k - HALF]), "step %d after SetFMUState: %s", k, log.message);
  }
  CHECK(same(first, again, HALF), "continuation after SetFMUState differs");
  CHECK(active(first, HALF), "the network produced no spikes: the comparison would be empty");

  size_t size = 0;
  CHECK(fmi3SerializedFMUStateSize(a, s, &size) == fmi3OK && size > 0, "size");
  uint8_t *bytes = malloc(size);
  CHECK(bytes && fmi3SerializeFMUState(a, s, bytes, size) == fmi3OK, "SerializeFMUState");
  fmi3Instance b = new3(&log, token);
  CHECK(b && init3(b, 11), "fresh instance");
  fmi3FMUState t = NULL;
  CHECK(fmi3DeserializeFMUState(b, bytes, size, &t) == fmi3OK && fmi3SetFMUState(b, t) == fmi3OK,
        "deserialize in a fresh instance: %s", log.message);
  for (int k = HALF; k < 2 * HALF; k++) {
    make_events(&e, k, 0, 5000);
    CHECK(step3(b, k * H, H, &e, &restored[k - HALF]), "step %d in the fresh instance: %s", k, log.message);
  }
  CHECK(same(first, restored, HALF), "continuation after deserialization differs");
  /* the wrapper's start time (bytes 24..31) no longer fits the core's time: refused with a message */
  {
    uint8_t *shifted = malloc(size);
    fmi3FMUState u = NULL;
    CHECK(shifted != NULL, "malloc");
    memcpy(shifted, bytes, size);
    shifted[29] ^= 0x40; /* start_us changed by 2^46 us */
    log.message[0] = 0;
    CHECK(fmi3DeserializeFMUState(b, shifted, size, &u) == fmi3Error && strstr(log.message, "inconsistent times"),
          "a state with a shifted start time: %s", log.message);
    free(shifted);
  }
  /* a state set before initialization is kept through it (its time counts, not startTime) */
  {
    fmi3Instance early = new3(&log, token);
    fmi3FMUState w = NULL;
    fmi3ValueReference vr_seed_ = 23;
    fmi3UInt64 seed = 11;
    CHECK(early && fmi3SetUInt64(early, &vr_seed_, 1, &seed, 1) == fmi3OK &&
              fmi3DeserializeFMUState(early, bytes, size, &w) == fmi3OK && fmi3SetFMUState(early, w) == fmi3OK &&
              fmi3EnterInitializationMode(early, 0, 0, 0, 0, 0) == fmi3OK && fmi3ExitInitializationMode(early) == fmi3OK,
          "state set in Instantiated: %s", log.message);
    static outputs late[HALF];
    for (int k = HALF; k < 2 * HALF; k++) {
      make_events(&e, k, 0, 5000);
      CHECK(step3(early, k * H, H, &e, &late[k - HALF]), "step %d after a state set in Instantiated: %s", k,
            log.message);
    }
    CHECK(same(first, late, HALF), "continuation of a state set before initialization differs");
    fmi3FreeFMUState(early, &w);
    fmi3FreeInstance(early);
  }
  /* corrupted bytes: refused with a log line, or accepted only if every value is in range; never a crash */
  {
    uint8_t *bad = malloc(size);
    uint64_t r = 0x2545F4914F6CDD1Dull;
    int refused = 0;
    for (int trial = 0; trial < 200 && bad; trial++) {
      memcpy(bad, bytes, size);
      for (int flips = 0; flips < 1 + trial % 4; flips++) {
        r ^= r << 13, r ^= r >> 7, r ^= r << 17;
        bad[r % size] ^= (uint8_t)(1u + (r >> 32) % 255u);
      }
      fmi3FMUState v = NULL;
      int before = log.count;
      if (fmi3DeserializeFMUState(b, bad, size, &v) != fmi3OK || fmi3SetFMUState(b, v) != fmi3OK) {
        refused++;
        CHECK(log.count > before, "corrupted state refused without a log line");
      } else {
        make_events(&e, 2 * HALF, 0, 5000);
        fmi3Float64 now = 0;
        fmi3GetFloat64(b, &vr_time, 1, &now, 1);
        step3(b, now, H, &e, &restored[0]); /* may be refused (time), must not crash */
      }
      fmi3FreeFMUState(b, &v);
    }
    CHECK(refused > 0, "no corrupted state was refused");
    free(bad);
  }
  /* the bytes of a state are refused by an instance with other parameters */
  fmi3Instance c = new3(&log, token);
  CHECK(c && init3(c, 12), "instance with another seed");
  fmi3FMUState u = NULL;
  REFUSED(log, fmi3DeserializeFMUState(c, bytes, size, &u), "other parameters");
  fmi3FreeFMUState(a, &s);
  fmi3FreeFMUState(b, &t);
  free(bytes);
  fmi3FreeInstance(a);
  fmi3FreeInstance(b);
  fmi3FreeInstance(c);
  printf("%s state3\n", failures > before ? "FAIL" : "PASS");
}

static void state2(void) {
  char token[GF_FMU_TOKEN_LEN];
  token_of(2, token);
  log_record log = {0};
  fmi2CallbackFunctions cb = callbacks2(&log);
  int before = failures;
  static outputs first[HALF], again[HALF], restored[HALF];
  step_events e;
  outputs o;
  fmi2Component a = fmi2Instantiate("a", fmi2CoSimulation, token, NULL, &cb, 0, 0);
  CHECK(a && init2(a, 11), "init: %s", log.message);
  if (!a) return;
  for (int k = 0; k < HALF; k++) {
    make_events(&e, k, 0, 5000);
    CHECK(step2(a, k * H, H, &e, &o), "step %d: %s", k, log.message);
  }
  fmi2FMUstate s = NULL;
  CHECK(fmi2GetFMUstate(a, &s) == fmi2OK, "GetFMUstate");
  for (int k = HALF; k < 2 * HALF; k++) {
    make_events(&e, k, 0, 5000);
    CHECK(step2(a, k * H, H, &e, &first[k - HALF]), "step %d", k);
  }
  CHECK(fmi2SetFMUstate(a, s) == fmi2OK, "SetFMUstate");
  for (int k = HALF; k < 2 * HALF; k++) {
    make_events(&e, k, 0, 5000);
    CHECK(step2(a, k * H, H, &e, &again[k - HALF]), "step %d again", k);
  }
  CHECK(same(first, again, HALF) && active(first, HALF), "continuation after SetFMUstate differs or is silent");
  size_t size = 0;
  CHECK(fmi2SerializedFMUstateSize(a, s, &size) == fmi2OK, "size");
  fmi2Byte *bytes = malloc(size);
  CHECK(bytes && fmi2SerializeFMUstate(a, s, bytes, size) == fmi2OK, "serialize");
  fmi2Component b = fmi2Instantiate("b", fmi2CoSimulation, token, NULL, &cb, 0, 0);
  fmi2FMUstate t = NULL;
  CHECK(b && init2(b, 11) && fmi2DeSerializeFMUstate(b, bytes, size, &t) == fmi2OK && fmi2SetFMUstate(b, t) == fmi2OK,
        "deserialize: %s", log.message);
  for (int k = HALF; k < 2 * HALF; k++) {
    make_events(&e, k, 0, 5000);
    CHECK(step2(b, k * H, H, &e, &restored[k - HALF]), "step %d restored", k);
  }
  CHECK(same(first, restored, HALF), "continuation after deserialization differs");
  fmi2Component early = fmi2Instantiate("early", fmi2CoSimulation, token, NULL, &cb, 0, 0);
  fmi2FMUstate w = NULL;
  fmi2ValueReference vr_seed_ = 23;
  fmi2Integer seed = 11;
  CHECK(early && fmi2SetInteger(early, &vr_seed_, 1, &seed) == fmi2OK &&
            fmi2DeSerializeFMUstate(early, bytes, size, &w) == fmi2OK && fmi2SetFMUstate(early, w) == fmi2OK &&
            fmi2SetupExperiment(early, 0, 0, 0, 0, 0) == fmi2OK && fmi2EnterInitializationMode(early) == fmi2OK &&
            fmi2ExitInitializationMode(early) == fmi2OK,
        "state set in Instantiated: %s", log.message);
  for (int k = HALF; k < 2 * HALF; k++) {
    make_events(&e, k, 0, 5000);
    CHECK(step2(early, k * H, H, &e, &again[k - HALF]), "step %d after a state set in Instantiated", k);
  }
  CHECK(same(first, again, HALF), "continuation of a state set before initialization differs");
  fmi2FreeFMUstate(early, &w);
  fmi2FreeInstance(early);
  fmi2FreeFMUstate(a, &s);
  fmi2FreeFMUstate(b, &t);
  free(bytes);
  fmi2FreeInstance(a);
  fmi2FreeInstance(b);
  printf("%s state2\n", failures > before ? "FAIL" : "PASS");
}

/* ---- life cycles and simultaneous instances ---------------------------------------------------------------- */

static void cycles(void) {
  char token3[GF_FMU_TOKEN_LEN], token2[GF_FMU_TOKEN_LEN];
  token_of(3, token3);
  token_of(2, token2);
  log_record log = {0};
  fmi2CallbackFunctions cb = callbacks2(&log);
  int before = failures;
  step_events e;
  outputs o;
  make_events(&e, 0, 0, 5000);
  /* 1000 instantiate/free cycles; every 100th runs through initialization and one step */
  for (int k = 0; k < 1000; k++) {
    fmi3Instance a = new3(&log, token3);
    fmi2Component b = fmi2Instantiate("b", fmi2CoSimulation, token2, NULL, &cb, 0, 0);
    CHECK(a && b, "cycle %d: instantiation failed", k);
    if (k % 100 == 0) {
      CHECK(init3(a, (uint64_t)k) && step3(a, 0, H, &e, &o), "cycle %d FMI 3.0: %s", k, log.message);
      CHECK(init2(b, k) && step2(b, 0, H, &e, &o), "cycle %d FMI 2.0: %s", k, log.message);
    }
    fmi3FreeInstance(a);
    fmi2FreeInstance(b);
  }
  printf("%s cycles\n", failures > before ? "FAIL" : "PASS");
}

enum { INSTANCES = 10, RUN = 12 };

static void instances(void) {
  char token[GF_FMU_TOKEN_LEN];
  token_of(3, token);
  static log_record logs[INSTANCES];
  static outputs together[INSTANCES][RUN], alone[INSTANCES][RUN];
  int before = failures;
  fmi3Instance fmu[INSTANCES];
  step_events e;
  /* ten instances stepped in lockstep, each with its own events and seed */
  for (int i = 0; i < INSTANCES; i++) {
    fmu[i] = new3(&logs[i], token);
    CHECK(fmu[i] && init3(fmu[i], (uint64_t)(100 + i)), "instance %d: %s", i, logs[i].message);
  }
  for (int k = 0; k < RUN; k++)
    for (int i = 0; i < INSTANCES; i++) {
      make_events(&e, k, (unsigned)i, 5000);
      CHECK(step3(fmu[i], k * H, H, &e, &together[i][k]), "instance %d step %d: %s", i, k, logs[i].message);
    }
  for (int i = 0; i < INSTANCES; i++) fmi3FreeInstance(fmu[i]);
  /* the same runs one at a time */
  for (int i = 0; i < INSTANCES; i++) {
    fmi3Instance solo = new3(&logs[i], token);
    CHECK(solo && init3(solo, (uint64_t)(100 + i)), "solo %d", i);
    for (int k = 0; k < RUN; k++) {
      make_events(&e, k, (unsigned)i, 5000);
      CHECK(step3(solo, k * H, H, &e, &alone[i][k]), "solo %d step %d", i, k);
    }
    fmi3FreeInstance(solo);
    CHECK(same(together[i], alone[i], RUN), "instance %d: outputs with 9 other instances differ from a solo run", i);
  }
  int differ = 0;
  for (int i = 1; i < INSTANCES; i++) differ |= !same(together[0], together[i], RUN);
  CHECK(differ, "all ten instances gave the same outputs: the cross-talk check would be blind");
  printf("%s instances\n", failures > before ? "FAIL" : "PASS");
}

/* Proof that the leak check of this program is armed. */
static void leak_canary(void) {
  char token[GF_FMU_TOKEN_LEN];
  token_of(3, token);
  log_record log = {0};
  fmi3Instance fmu = new3(&log, token);
  fmi3FMUState state = NULL;
  CHECK(fmu && init3(fmu, 1) && fmi3GetFMUState(fmu, &state) == fmi3OK, "canary state: %s", log.message);
  state = NULL; /* lost without fmi3FreeFMUState */
  fmi3FreeInstance(fmu);
  printf("canary: one FMU state lost\n");
  fflush(stdout);
}

/* ---- FMI 3.0 spike list: capacity changes, reads, overflow, FMU state, reset (under the sanitizers) ---------- */

static int spike_list3(fmi3Instance fmu, uint32_t capacity, uint32_t *count, uint32_t *lost, uint32_t *ids,
                       int32_t *t_us) {
  const fmi3ValueReference head[2] = {31, 32}, arrays[2] = {33, 34}, vr_t = 35;
  uint32_t values[2];
  if (fmi3GetUInt32(fmu, head, 2, values, 2) != fmi3OK) return 0;
  *count = values[0], *lost = values[1];
  return fmi3GetUInt32(fmu, arrays, 2, ids, 2 * (size_t)capacity) == fmi3OK &&
         fmi3GetInt32(fmu, &vr_t, 1, t_us, capacity) == fmi3OK;
}

static void spikes3(void) {
  char token[GF_FMU_TOKEN_LEN];
  token_of(3, token);
  log_record log = {0};
  const fmi3ValueReference vr_list = 30, vr_neuron = 34;
  static uint32_t ids[2 * 4096];
  static int32_t t_us[4096];
  uint32_t count = 0, lost = 0;
  step_events e;
  outputs o;
  for (uint64_t capacity = 0; capacity <= 4096; capacity = capacity ? capacity * 64 : 1) { /* 0, 1, 64, 4096 */
    fmi3Instance fmu = new3(&log, token);
    CHECK(fmu != NULL, "instantiate: %s", log.message);
    if (!fmu) return;
    CHECK(fmi3EnterConfigurationMode(fmu) == fmi3OK, "configuration mode");
    uint64_t too_many = GF_FMU_SPIKE_LIST_MAX + 1;
    REFUSED(log, fmi3SetUInt64(fmu, &vr_list, 1, &too_many, 1), "spikes.list_capacity = 65537 is out of range");
    CHECK(fmi3SetUInt64(fmu, &vr_list, 1, &capacity, 1) == fmi3OK, "capacity %llu: %s",
          (unsigned long long)capacity, log.message);
    CHECK(fmi3ExitConfigurationMode(fmu) == fmi3OK && init3(fmu, 5), "init: %s", log.message);
    REFUSED(log, fmi3SetUInt64(fmu, &vr_list, 1, &capacity, 1), "Configuration Mode");
    REFUSED(log, fmi3GetUInt32(fmu, &vr_neuron, 1, ids, (size_t)capacity + 1), "nValues");
    uint64_t listed = 0, total = 0, dropped = 0;
    fmi3FMUState state = NULL;
    for (int k = 0; k < 60; k++) {
      make_events(&e, k, 3, 5000);
      CHECK(step3(fmu, k * 0.005, 0.005, &e, &o), "step %d: %s", k, log.message);
      CHECK(spike_list3(fmu, (uint32_t)capacity, &count, &lost, ids, t_us), "spike list %d: %s", k, log.message);
      uint32_t sum = 0;
      for (int p = 0; p < GF_FMU_POPULATION_COUNT; p++) sum += o.spikes[p];
      CHECK(count <= capacity && count + (capacity ? lost : 0) == (capacity ? sum : 0) && (capacity || !lost),
            "step %d: %u listed + %u lost, %u counted, capacity %llu", k, count, lost, sum,
            (unsigned long long)capacity);
      for (uint32_t i = 0; i < count; i++)
        CHECK(ids[i] < GF_FMU_POPULATION_COUNT && t_us[i] > 0 && t_us[i] <= 5000, "spike %u: population %u t %d", i,
              ids[i], t_us[i]);
      listed += count, dropped += lost, total += sum;
      if (k == 30) CHECK(fmi3GetFMUState(fmu, &state) == fmi3OK, "GetFMUState: %s", log.message);
    }
    CHECK(total > 0 && listed + dropped == (capacity ? total : 0), "capacity %llu: %llu listed, %llu lost of %llu",
          (unsigned long long)capacity, (unsigned long long)listed, (unsigned long long)dropped,
          (unsigned long long)total);
    CHECK(fmi3SetFMUState(fmu, state) == fmi3OK, "SetFMUState: %s", log.message);
    CHECK(spike_list3(fmu, (uint32_t)capacity, &count, &lost, ids, t_us) && count == 0 && lost == 0,
          "a restored state lists %u spikes, %u lost", count, lost);
    CHECK(fmi3FreeFMUState(fmu, &state) == fmi3OK, "FreeFMUState");
    uint64_t after_reset = 0;
    CHECK(fmi3Reset(fmu) == fmi3OK && fmi3EnterConfigurationMode(fmu) == fmi3OK &&
              fmi3GetUInt64(fmu, &vr_list, 1, &after_reset, 1) == fmi3OK && after_reset == GF_FMU_SPIKE_LIST_DEFAULT,
          "reset: capacity %llu", (unsigned long long)after_reset);
    fmi3FreeInstance(fmu);
  }
  printf("spikes3: done\n");
}

int main(int argc, char **argv) {
  const char *what = argc > 1 ? argv[1] : "all";
  if (!strcmp(what, "leak-canary")) {
    leak_canary();
    return 0;
  }
  int all = !strcmp(what, "all"), known = all;
  if (all || !strcmp(what, "misuse3")) known = 1, misuse3();
  if (all || !strcmp(what, "misuse2")) known = 1, misuse2();
  if (all || !strcmp(what, "state3")) known = 1, state3();
  if (all || !strcmp(what, "state2")) known = 1, state2();
  if (all || !strcmp(what, "cycles")) known = 1, cycles();
  if (all || !strcmp(what, "instances")) known = 1, instances();
  if (all || !strcmp(what, "spikes3")) known = 1, spikes3();
  if (!known) {
    fprintf(stderr, "usage: gf_fmu_misuse misuse3|misuse2|state3|state2|cycles|instances|spikes3|all\n");
    return 2;
  }
  printf("%d checks, %d failed\n", checks, failures);
  return failures ? 1 : 0;
}
