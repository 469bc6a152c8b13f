/* The FMI-independent part of the GapFinderSNN FMUs: see gf_fmu_instance.h. */
#include "gf_fmu_instance.h"

#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gf_fmu_populations.h"

static const char *const population_names[] = {GF_FMU_POPULATION_NAMES};
enum { POPULATIONS = GF_FMU_POPULATION_COUNT };
_Static_assert(POPULATIONS <= GF_FMU_MAX_POPULATIONS, "too many populations for the FMU's spike outputs");

#define STATE_MAGIC "GFFMUST"
#define STATE_FORMAT 1

/* ---- logging ------------------------------------------------------------------------------------------ */

void gf_fmu_log(const gf_fmu *fmu, gf_fmu_status status, const char *category, const char *format, ...) {
  if (!fmu || !fmu->logger || !fmu->importer_logger) return;
  int enabled = status >= GF_FMU_ERROR ? fmu->log_errors : status == GF_FMU_WARNING ? fmu->log_warnings
                                                                                     : fmu->log_events;
  if (!enabled) return;
  char message[1024];
  va_list args;
  va_start(args, format);
  vsnprintf(message, sizeof message, format, args);
  va_end(args);
  fmu->logger(fmu, status, category, message);
}

#define LOG_ERROR(fmu, ...) (gf_fmu_log((fmu), GF_FMU_ERROR, GF_FMU_LOG_ERROR, __VA_ARGS__), GF_FMU_ERROR)

gf_fmu_status gf_fmu_set_logging(gf_fmu *fmu, int on, size_t n, const char *const categories[]) {
  if (n > 0 && !categories) return LOG_ERROR(fmu, "categories = NULL with nCategories = %zu", n);
  for (size_t i = 0; i < n; i++) {
    const char *c = categories[i];
    if (!c || (strcmp(c, GF_FMU_LOG_EVENTS) && strcmp(c, GF_FMU_LOG_ERROR) && strcmp(c, GF_FMU_LOG_WARNING)))
      return LOG_ERROR(fmu, "unknown log category \"%s\" (known: %s, %s, %s)", c ? c : "(NULL)",
                       GF_FMU_LOG_EVENTS, GF_FMU_LOG_ERROR, GF_FMU_LOG_WARNING);
  }
  if (n == 0) {
    fmu->log_events = fmu->log_errors = fmu->log_warnings = on;
    return GF_FMU_OK;
  }
  for (size_t i = 0; i < n; i++) {
    if (!strcmp(categories[i], GF_FMU_LOG_EVENTS)) fmu->log_events = on;
    if (!strcmp(categories[i], GF_FMU_LOG_ERROR)) fmu->log_errors = on;
    if (!strcmp(categories[i], GF_FMU_LOG_WARNING)) fmu->log_warnings = on;
  }
  return GF_FMU_OK;
}

const char *gf_fmu_state_name(gf_fmu_state state) {
  switch (state) {
    case GF_FMU_INSTANTIATED: return "Instantiated";
    case GF_FMU_CONFIGURATION_MODE: return "Configuration Mode";
    case GF_FMU_INITIALIZATION_MODE: return "Initialization Mode";
    case GF_FMU_STEP_MODE: return "Step Mode";
    case GF_FMU_TERMINATED: return "Terminated";
  }
  return "?";
}

int gf_fmu_allowed(gf_fmu *fmu, const char *function, unsigned mask) {
  if (fmu->state & mask) return 1;
  gf_fmu_log(fmu, GF_FMU_ERROR, GF_FMU_LOG_ERROR, "%s: illegal call sequence, not allowed in %s", function,
             gf_fmu_state_name(fmu->state));
  return 0;
}

/* ---- life cycle --------------------------------------------------------------------------------------- */

static void free_core(gf_fmu *fmu) {
  gf_data_free(fmu->data);
  gf_model_free(fmu->model);
  free(fmu->core_counts);
  fmu->data = NULL;
  fmu->model = NULL;
  fmu->core_counts = NULL;
  fmu->restored = 0;
}

static void free_inputs(int32_t *field[GF_FMU_FIELDS], gf_event *events) {
  for (int f = 0; f < GF_FMU_FIELDS; f++) free(field[f]);
  free(events);
}

/* Event arrays for `capacity` events, zeroed; the old ones are replaced only once the new ones exist. */
static gf_fmu_status alloc_inputs(gf_fmu *fmu, size_t capacity) {
  int32_t *field[GF_FMU_FIELDS];
  int ok = 1;
  for (int f = 0; f < GF_FMU_FIELDS; f++) ok &= (field[f] = calloc(capacity, sizeof(int32_t))) != NULL;
  gf_event *events = calloc(capacity, sizeof(gf_event));
  if (!ok || !events) {
    free_inputs(field, events);
    return LOG_ERROR(fmu, "out of memory for %zu events", capacity);
  }
  free_inputs(fmu->field, fmu->events);
  memcpy(fmu->field, field, sizeof field);
  fmu->events = events;
  fmu->capacity = capacity;
  fmu->count = 0;
  return GF_FMU_OK;
}

/* The spike list for `capacity` spikes (none for 0); a core that exists records into it from now on. */
static gf_fmu_status alloc_list(gf_fmu *fmu, size_t capacity) {
  gf_spike *list = capacity ? calloc(capacity, sizeof *list) : NULL;
  if (capacity && !list) return LOG_ERROR(fmu, "out of memory for a spike list of %zu spikes", capacity);
  if (fmu->data) gf_record_spikes(fmu->data, list, capacity);
  free(fmu->list);
  fmu->list = list;
  fmu->list_capacity = capacity;
  return GF_FMU_OK;
}

static gf_fmu_status set_defaults(gf_fmu *fmu) {
  free_core(fmu);
  if (fmu->fmi_version == 3 && alloc_list(fmu, GF_FMU_SPIKE_LIST_DEFAULT) != GF_FMU_OK) return GF_FMU_ERROR;
  fmu->network = GF_NETWORK_NEST;
  fmu->profile = GF_PROFILE_PAPER;
  fmu->input_mode = GF_INPUT_EVENTS;
  gf_config defaults;
  if (gf_config_init(&defaults, GF_NETWORK_NEST, GF_PROFILE_PAPER) != GF_OK)
    return LOG_ERROR(fmu, "the SNN core refused its default configuration");
  fmu->seed = defaults.seed;
  memset(fmu->param_set, 0, sizeof fmu->param_set);
  fmu->start_us = fmu->time_us = 0;
  memset(&fmu->outputs, 0, sizeof fmu->outputs);
  memset(fmu->spikes, 0, sizeof fmu->spikes);
  fmu->state = GF_FMU_INSTANTIATED;
  return alloc_inputs(fmu, fmu->fmi_version == 2 ? GF_FMU_FMI2_CAPACITY : GF_FMU_CAPACITY_DEFAULT);
}

gf_fmu *gf_fmu_new(int fmi_version, const char *instance_name, gf_fmu_logger logger,
                   gf_fmu_any_function importer_logger, void *importer_environment, int logging_on) {
  gf_fmu *fmu = calloc(1, sizeof *fmu);
  if (!fmu) return NULL;
  fmu->fmi_version = fmi_version;
  snprintf(fmu->instance_name, sizeof fmu->instance_name, "%s", instance_name ? instance_name : "");
  fmu->logger = logger;
  fmu->importer_logger = importer_logger;
  fmu->importer_environment = importer_environment;
  fmu->log_events = logging_on;
  fmu->log_errors = fmu->log_warnings = 1;
  if (gf_fmu_table_build(&fmu->table, fmi_version, population_names, POPULATIONS) != GF_OK) {
    gf_fmu_log(fmu, GF_FMU_ERROR, GF_FMU_LOG_ERROR, "the variable table could not be built");
    free(fmu);
    return NULL;
  }
  if (set_defaults(fmu) != GF_FMU_OK) {
    gf_fmu_free(fmu);
    return NULL;
  }
  return fmu;
}

void gf_fmu_free(gf_fmu *fmu) {
  if (!fmu) return;
  free_core(fmu);
  free_inputs(fmu->field, fmu->events);
  free(fmu->list);
  free(fmu);
}

gf_fmu_status gf_fmu_reset(gf_fmu *fmu) {
  gf_fmu_log(fmu, GF_FMU_OK, GF_FMU_LOG_EVENTS, "reset to the state after instantiation");
  return set_defaults(fmu);
}

/* ---- parameters and the core -------------------------------------------------------------------------- */

/* The configuration the core is built from: network/profile defaults, then every parameter set explicitly. */
static gf_status build_config(const gf_fmu *fmu, gf_config *cfg) {
  gf_status status = gf_config_init(cfg, (gf_network)fmu->network, (gf_profile)fmu->profile);
  if (status != GF_OK) return status;
  cfg->input_mode = (gf_input_mode)fmu->input_mode;
  cfg->seed = fmu->seed;
  for (int i = 0; i < gf_param_count(); i++)
    if (fmu->param_set[i]) cfg->value[i] = fmu->param[i];
  return GF_OK;
}

static uint64_t config_hash(const gf_config *cfg, size_t capacity) {
  uint64_t words[5 + GF_MAX_PARAMS] = {(uint64_t)cfg->network, (uint64_t)cfg->profile,
                                       (uint64_t)cfg->input_mode, cfg->seed, (uint64_t)capacity};
  int n = 5 + gf_param_count();
  for (int i = 5; i < n; i++) memcpy(&words[i], &cfg->value[i - 5], sizeof words[i]);
  uint64_t h = 0xcbf29ce484222325ull;
  for (int w = 0; w < n; w++)
    for (int b = 0; b < 8; b++) h = (h ^ ((words[w] >> (8 * b)) & 0xff)) * 0x100000001b3ull;
  return h;
}

static void read_outputs(gf_fmu *fmu) {
  gf_get_outputs(fmu->model, fmu->data, &fmu->outputs);
  gf_spike_counts(fmu->model, fmu->data, fmu->core_counts);
  for (int p = 0; p < POPULATIONS; p++)
    fmu->spikes[p] = fmu->core_population[p] >= 0 ? fmu->core_counts[fmu->core_population[p]] : 0;
}

/* Creates the core from the parameters when first needed (an output read in Initialization Mode, the exit of
 * Initialization Mode, an FMU state); a parameter change in Initialization Mode discards it again. */
static gf_fmu_status ensure_core(gf_fmu *fmu) {
  if (fmu->model) return GF_FMU_OK;
  gf_config cfg;
  char msg[GF_MSG_LEN] = "";
  if (build_config(fmu, &cfg) != GF_OK) return LOG_ERROR(fmu, "network/profile combination refused by the SNN core");
  if (gf_config_validate(&cfg, msg, sizeof msg) != GF_OK) return LOG_ERROR(fmu, "parameters rejected: %s", msg);
  if (gf_model_create(&cfg, &fmu->model, msg, sizeof msg) != GF_OK) {
    fmu->model = NULL;
    return LOG_ERROR(fmu, "the SNN could not be created: %s", msg);
  }
  if (fmu->capacity > gf_event_capacity(fmu->model)) {
    size_t core_capacity = gf_event_capacity(fmu->model);
    free_core(fmu);
    return LOG_ERROR(fmu, "events.capacity = %zu exceeds the SNN core's event queue of %zu (parameter event_capacity)",
                     fmu->capacity, core_capacity);
  }
  int n = gf_population_count(fmu->model);
  fmu->core_counts = calloc(n > 0 ? (size_t)n : 1, sizeof(uint32_t));
  if (gf_data_create(fmu->model, &fmu->data) != GF_OK || !fmu->core_counts) {
    fmu->data = NULL;
    free_core(fmu);
    return LOG_ERROR(fmu, "out of memory creating the SNN state");
  }
  for (int p = 0; p < POPULATIONS; p++) {
    fmu->core_population[p] = -1;
    for (int c = 0; c < n; c++)
      if (!strcmp(population_names[p], gf_population_name(fmu->model, c))) {
        fmu->core_population[p] = c;
        fmu->fmu_population[c] = p; /* every core population is in the list: it is generated from the core */
      }
  }
  gf_record_spikes(fmu->data, fmu->list, fmu->list_capacity);
  fmu->list_t0_us = 0;
  fmu->config_hash = config_hash(&cfg, fmu->capacity);
  fmu->time_us = fmu->start_us;
  read_outputs(fmu);
  gf_fmu_log(fmu, GF_FMU_OK, GF_FMU_LOG_EVENTS, "SNN created: %d neurons, %ld synapses, %d populations",
             gf_neuron_count(fmu->model), gf_synapse_count(fmu->model), n);
  return GF_FMU_OK;
}

static double effective_param(const gf_fmu *fmu, int i) {
  if (fmu->param_set[i]) return fmu->param[i];
  gf_config cfg;
  if (gf_config_init(&cfg, (gf_network)fmu->network, (gf_profile)fmu->profile) != GF_OK) return NAN;
  return cfg.value[i];
}

/* ---- values ------------------------------------------------------------------------------------------- */

/* Elements an array variable holds (FMI 2.0: the event arrays behind the scalars); 1 for a scalar. */
static size_t array_length(const gf_fmu *fmu, const gf_fmu_var *var) {
  switch (var->dimension) {
    case GF_FMU_DIM_EVENTS: return fmu->capacity;
    case GF_FMU_DIM_SPIKE_LIST: return fmu->list_capacity;
    case GF_FMU_DIM_NONE: break;
  }
  return 1;
}

size_t gf_fmu_elements(const gf_fmu *fmu, const gf_fmu_var *var) {
  return fmu->fmi_version == 3 ? array_length(fmu, var) : 1;
}

static size_t listed_spikes(const gf_fmu *fmu, size_t *lost) {
  *lost = 0;
  return fmu->data ? gf_recorded_spikes(fmu->data, lost) : 0;
}

gf_fmu_status gf_fmu_get_list(gf_fmu *fmu, const gf_fmu_var *var, void *values, size_t n) {
  if (var->role != GF_FMU_ROLE_SPIKE_LIST || var->dimension != GF_FMU_DIM_SPIKE_LIST || n != fmu->list_capacity)
    return LOG_ERROR(fmu, "%s: %zu values asked for, the spike list has %zu", var->name, n, fmu->list_capacity);
  if (fmu->model == NULL && ensure_core(fmu) != GF_FMU_OK) return GF_FMU_ERROR;
  size_t lost, count = listed_spikes(fmu, &lost);
  const gf_spike *s = fmu->list;
  switch ((gf_fmu_list_field)var->index) {
    case GF_FMU_LIST_POPULATION:
      for (size_t k = 0; k < count; k++) ((uint32_t *)values)[k] = (uint32_t)fmu->fmu_population[s[k].population];
      break;
    case GF_FMU_LIST_NEURON:
      for (size_t k = 0; k < count; k++) ((uint32_t *)values)[k] = (uint32_t)s[k].neuron;
      break;
    case GF_FMU_LIST_T_US:
      for (size_t k = 0; k < count; k++) ((int32_t *)values)[k] = (int32_t)(s[k].t_us - fmu->list_t0_us);
      break;
    case GF_FMU_LIST_COUNT:
    case GF_FMU_LIST_LOST: break;
  }
  memset((uint32_t *)values + count, 0, (n - count) * sizeof(uint32_t)); /* both element types are 32 bits */
  return GF_FMU_OK;
}

static double as_double(gf_fmu_type type, gf_fmu_value v) {
  switch (type) {
    case GF_FMU_FLOAT64: return v.f64;
    case GF_FMU_INT32: return (double)v.i32;
    case GF_FMU_UINT32: return (double)v.u32;
    case GF_FMU_UINT64: return (double)v.u64;
  }
  return NAN;
}

static void format_value(char *buf, size_t size, gf_fmu_type type, gf_fmu_value v) {
  switch (type) {
    case GF_FMU_FLOAT64: snprintf(buf, size, "%.17g", v.f64); break;
    case GF_FMU_INT32: snprintf(buf, size, "%" PRId32, v.i32); break;
    case GF_FMU_UINT32: snprintf(buf, size, "%" PRIu32, v.u32); break;
    case GF_FMU_UINT64: snprintf(buf, size, "%" PRIu64, v.u64); break;
  }
}

static void element_name(const gf_fmu_var *var, size_t element, char *buf, size_t size) {
  if (var->dimension != GF_FMU_DIM_NONE)
    snprintf(buf, size, "%s[%zu]", var->name, element + 1); /* 1-based, as the FMI 2.0 structured names */
  else
    snprintf(buf, size, "%s", var->name);
}

gf_fmu_status gf_fmu_get(gf_fmu *fmu, const gf_fmu_var *var, size_t element, gf_fmu_value *value) {
  if (element >= array_length(fmu, var)) return LOG_ERROR(fmu, "%s has no element %zu", var->name, element + 1);
  switch (var->role) {
    case GF_FMU_ROLE_TIME: value->f64 = gf_fmu_time(fmu); break;
    case GF_FMU_ROLE_CAPACITY:
      value->u64 = var->index == GF_FMU_DIM_SPIKE_LIST ? fmu->list_capacity : fmu->capacity;
      break;
    case GF_FMU_ROLE_COUNT: value->i32 = fmu->count; break;
    case GF_FMU_ROLE_EVENT_FIELD: value->i32 = fmu->field[var->index][element]; break; /* arrays: capacity long */
    case GF_FMU_ROLE_OUTPUT:
      if (ensure_core(fmu) != GF_FMU_OK) return GF_FMU_ERROR;
      switch ((gf_fmu_output)var->index) {
        case GF_FMU_OUT_FORWARD_VELOCITY: value->f64 = fmu->outputs.forward_velocity; break;
        case GF_FMU_OUT_YAW_RATE: value->f64 = fmu->outputs.yaw_rate; break;
        case GF_FMU_OUT_TURNING: value->i32 = (int32_t)fmu->outputs.turning; break;
        case GF_FMU_OUT_WINNER: value->i32 = fmu->outputs.winner; break;
        case GF_FMU_OUT_OFI_RATE: value->f64 = fmu->outputs.ofi_rate_hz; break;
      }
      break;
    case GF_FMU_ROLE_SETTING:
      switch ((gf_fmu_setting)var->index) {
        case GF_FMU_SET_NETWORK: value->i32 = fmu->network; break;
        case GF_FMU_SET_PROFILE: value->i32 = fmu->profile; break;
        case GF_FMU_SET_INPUT_MODE: value->i32 = fmu->input_mode; break;
        case GF_FMU_SET_SEED:
          if (var->type == GF_FMU_UINT64) value->u64 = fmu->seed;
          else value->i32 = (int32_t)fmu->seed;
          break;
      }
      break;
    case GF_FMU_ROLE_SPIKES:
      if (fmu->model == NULL && ensure_core(fmu) != GF_FMU_OK) return GF_FMU_ERROR;
      if (var->type == GF_FMU_UINT32) value->u32 = fmu->spikes[var->index];
      else value->i32 = (int32_t)fmu->spikes[var->index];
      break;
    case GF_FMU_ROLE_SPIKE_LIST: {
      if (fmu->model == NULL && ensure_core(fmu) != GF_FMU_OK) return GF_FMU_ERROR;
      size_t lost, count = listed_spikes(fmu, &lost);
      if (var->index == GF_FMU_LIST_COUNT) {
        value->u32 = (uint32_t)count;
        break;
      }
      if (var->index == GF_FMU_LIST_LOST) {
        value->u32 = lost > UINT32_MAX ? UINT32_MAX : (uint32_t)lost;
        break;
      }
      const gf_spike *s = &fmu->list[element];
      if (var->index == GF_FMU_LIST_POPULATION) value->u32 = element < count ? (uint32_t)fmu->fmu_population[s->population] : 0;
      if (var->index == GF_FMU_LIST_NEURON) value->u32 = element < count ? (uint32_t)s->neuron : 0;
      if (var->index == GF_FMU_LIST_T_US) value->i32 = element < count ? (int32_t)(s->t_us - fmu->list_t0_us) : 0;
      break;
    }
    case GF_FMU_ROLE_PARAM: {
      double x = effective_param(fmu, var->index);
      if (var->type == GF_FMU_INT32) value->i32 = (int32_t)x;
      else value->f64 = x;
      break;
    }
  }
  return GF_FMU_OK;
}

/* Names and values are formatted only for a refusal: the setters run for every event element. */
typedef enum refusal { REFUSE_STATE, REFUSE_ELEMENT, REFUSE_FINITE, REFUSE_RANGE, REFUSE_CAPACITY } refusal;

static gf_fmu_status refuse(gf_fmu *fmu, const gf_fmu_var *var, size_t element, gf_fmu_value value, refusal why) {
  char name[96], text[64];
  element_name(var, element, name, sizeof name);
  format_value(text, sizeof text, var->type, value);
  switch (why) {
    case REFUSE_RANGE:
      return LOG_ERROR(fmu, "%s = %s is out of range [%.17g, %.17g]", name, text, var->min, var->max);
    case REFUSE_FINITE: return LOG_ERROR(fmu, "%s = %s is not a finite number", name, text);
    case REFUSE_CAPACITY: return LOG_ERROR(fmu, "%s = %s exceeds events.capacity = %zu", name, text, fmu->capacity);
    case REFUSE_ELEMENT: return LOG_ERROR(fmu, "%s has no element %zu", var->name, element + 1);
    case REFUSE_STATE: break;
  }
  {
    switch (var->causality) {
      case GF_FMU_INDEPENDENT:
      case GF_FMU_OUTPUT:
        return LOG_ERROR(fmu, "%s is an %s and cannot be set", name,
                         var->causality == GF_FMU_OUTPUT ? "output" : "independent variable");
      case GF_FMU_STRUCTURAL_PARAMETER:
        return LOG_ERROR(fmu, "structural parameter %s can only be set in Configuration Mode (now %s)", name,
                         gf_fmu_state_name(fmu->state));
      case GF_FMU_PARAMETER:
        return LOG_ERROR(fmu, "parameter %s is fixed: it can be set only before the end of initialization (now %s)",
                         name, gf_fmu_state_name(fmu->state));
      case GF_FMU_INPUT:
        return LOG_ERROR(fmu, "input %s cannot be set in %s", name, gf_fmu_state_name(fmu->state));
    }
  }
  return GF_FMU_ERROR;
}

static unsigned settable_in(gf_fmu_causality causality) {
  switch (causality) {
    case GF_FMU_STRUCTURAL_PARAMETER: return GF_FMU_CONFIGURATION_MODE;
    case GF_FMU_PARAMETER: return GF_FMU_INSTANTIATED | GF_FMU_INITIALIZATION_MODE;
    case GF_FMU_INPUT: return GF_FMU_INSTANTIATED | GF_FMU_INITIALIZATION_MODE | GF_FMU_STEP_MODE;
    case GF_FMU_INDEPENDENT:
    case GF_FMU_OUTPUT: return 0;
  }
  return 0;
}

gf_fmu_status gf_fmu_set(gf_fmu *fmu, const gf_fmu_var *var, size_t element, gf_fmu_value value) {
  if (!(fmu->state & settable_in(var->causality))) return refuse(fmu, var, element, value, REFUSE_STATE);
  if (element >= array_length(fmu, var)) return refuse(fmu, var, element, value, REFUSE_ELEMENT);
  double x = as_double(var->type, value);
  if (isnan(x) || isinf(x)) return refuse(fmu, var, element, value, REFUSE_FINITE);
  if ((!isnan(var->min) && x < var->min) || (!isnan(var->max) && x > var->max))
    return refuse(fmu, var, element, value, REFUSE_RANGE);

  switch (var->role) {
    case GF_FMU_ROLE_CAPACITY:
      if (var->index == GF_FMU_DIM_SPIKE_LIST) { /* the core only records into it: it stays */
        if (alloc_list(fmu, (size_t)value.u64) != GF_FMU_OK) return GF_FMU_ERROR;
        break;
      }
      /* new event arrays at once; the core's queue is checked against them when it is created */
      if (alloc_inputs(fmu, (size_t)value.u64) != GF_FMU_OK) return GF_FMU_ERROR;
      free_core(fmu);
      break;
    case GF_FMU_ROLE_COUNT:
      if ((size_t)value.i32 > fmu->capacity) return refuse(fmu, var, element, value, REFUSE_CAPACITY);
      fmu->count = value.i32;
      break;
    case GF_FMU_ROLE_EVENT_FIELD: fmu->field[var->index][element] = value.i32; break;
    case GF_FMU_ROLE_SETTING:
      switch ((gf_fmu_setting)var->index) {
        case GF_FMU_SET_NETWORK: fmu->network = value.i32; break;
        case GF_FMU_SET_PROFILE: fmu->profile = value.i32; break;
        case GF_FMU_SET_INPUT_MODE: fmu->input_mode = value.i32; break;
        case GF_FMU_SET_SEED: fmu->seed = var->type == GF_FMU_UINT64 ? value.u64 : (uint64_t)value.i32; break;
      }
      free_core(fmu);
      break;
    case GF_FMU_ROLE_PARAM:
      fmu->param[var->index] = x;
      fmu->param_set[var->index] = 1;
      free_core(fmu);
      break;
    case GF_FMU_ROLE_TIME:
    case GF_FMU_ROLE_OUTPUT:
    case GF_FMU_ROLE_SPIKES:
    case GF_FMU_ROLE_SPIKE_LIST: break; /* refused above by causality */
  }
  return GF_FMU_OK;
}

gf_fmu_status gf_fmu_set_field(gf_fmu *fmu, const gf_fmu_var *var, const int32_t *values, size_t n) {
  gf_fmu_value first = {.i32 = n ? values[0] : 0};
  if (var->role != GF_FMU_ROLE_EVENT_FIELD || n > fmu->capacity) return refuse(fmu, var, n, first, REFUSE_ELEMENT);
  if (!(fmu->state & settable_in(var->causality))) return refuse(fmu, var, 0, first, REFUSE_STATE);
  int32_t lo = isnan(var->min) ? INT32_MIN : (int32_t)var->min, hi = isnan(var->max) ? INT32_MAX : (int32_t)var->max;
  for (size_t k = 0; k < n; k++)
    if (values[k] < lo || values[k] > hi) return refuse(fmu, var, k, (gf_fmu_value){.i32 = values[k]}, REFUSE_RANGE);
  memcpy(fmu->field[var->index], values, n * sizeof *values);
  return GF_FMU_OK;
}

/* ---- time --------------------------------------------------------------------------------------------- */

double gf_fmu_time(const gf_fmu *fmu) { return (double)fmu->time_us * 1e-6; }

/* The longest simulated span after the start time (us): the core's time stays far from int64 overflow. */
#define GF_FMU_MAX_SPAN_US 1.0e18
/* The largest communication point (s) a time in integer microseconds holds. */
#define GF_FMU_MAX_TIME_S 9.0e12

/* Communication points are kept in integer microseconds (nearest). */
static int to_us(double seconds, int64_t *us) {
  if (!isfinite(seconds) || fabs(seconds) > GF_FMU_MAX_TIME_S) return 0;
  *us = llround(seconds * 1e6);
  return 1;
}

gf_fmu_status gf_fmu_set_start_time(gf_fmu *fmu, double start_time) {
  int64_t start_us;
  if (!to_us(start_time, &start_us)) return LOG_ERROR(fmu, "startTime = %.17g s is not a finite time", start_time);
  if (fmu->restored) return GF_FMU_OK; /* an FMU state set before initialization carries its own time */
  free_core(fmu);
  fmu->start_us = fmu->time_us = start_us;
  return GF_FMU_OK;
}

gf_fmu_status gf_fmu_exit_initialization(gf_fmu *fmu) {
  if (ensure_core(fmu) != GF_FMU_OK) return GF_FMU_ERROR;
  fmu->state = GF_FMU_STEP_MODE;
  gf_fmu_log(fmu, GF_FMU_OK, GF_FMU_LOG_EVENTS, "initialized at t = %.6f s", gf_fmu_time(fmu));
  return GF_FMU_OK;
}

gf_fmu_status gf_fmu_exit_configuration(gf_fmu *fmu) {
  fmu->state = GF_FMU_INSTANTIATED;
  return GF_FMU_OK;
}

gf_fmu_status gf_fmu_do_step(gf_fmu *fmu, double communication_point, double step_size) {
  int64_t t0, t1;
  if (!to_us(communication_point, &t0))
    return LOG_ERROR(fmu, "currentCommunicationPoint = %.17g s is not a finite time", communication_point);
  if (!to_us(communication_point + step_size, &t1))
    return LOG_ERROR(fmu, "communicationStepSize = %.17g s is not a finite time", step_size);
  if (t0 != fmu->time_us)
    return LOG_ERROR(fmu, "currentCommunicationPoint = %.17g s differs from the FMU time %.6f s", communication_point,
                     gf_fmu_time(fmu));
  if (t1 <= t0)
    return LOG_ERROR(fmu, "communicationStepSize = %.17g s must be at least 1 us", step_size);
  if ((double)t1 - (double)fmu->start_us > GF_FMU_MAX_SPAN_US)
    return LOG_ERROR(fmu, "communicationStepSize = %.17g s would end more than %.3g s after the start time",
                     step_size, GF_FMU_MAX_SPAN_US * 1e-6);
  int64_t span = t1 - t0;
  int64_t core_t0 = t0 - fmu->start_us;
  for (int32_t k = 0; k < fmu->count; k++) {
    int32_t t = fmu->field[GF_FMU_FIELD_T_US][k];
    if (t < 0 || t >= span)
      return LOG_ERROR(fmu, "events.t_us[%" PRId32 "] = %" PRId32 " us is outside this step [0, %" PRId64 ") us",
                       k + 1, t, span);
    fmu->events[k].x = fmu->field[GF_FMU_FIELD_X][k];
    fmu->events[k].y = fmu->field[GF_FMU_FIELD_Y][k];
    fmu->events[k].polarity = fmu->field[GF_FMU_FIELD_POLARITY][k];
    fmu->events[k].t_us = core_t0 + t;
  }
  char msg[GF_MSG_LEN] = "";
  if (gf_push_events(fmu->model, fmu->data, fmu->events, (size_t)fmu->count, msg, sizeof msg) != GF_OK)
    return LOG_ERROR(fmu, "events of the step at t = %.6f s rejected: %s", gf_fmu_time(fmu), msg);
  if (fmu->list) { /* this step's spikes only */
    gf_clear_spike_record(fmu->data);
    fmu->list_t0_us = core_t0;
  }
  if (gf_advance(fmu->model, fmu->data, t1 - fmu->start_us) != GF_OK)
    return LOG_ERROR(fmu, "the SNN refused to advance to t = %.6f s", (double)t1 * 1e-6);
  int32_t n_events = fmu->count;
  fmu->time_us = t1;
  fmu->count = 0; /* events are consumed by exactly one doStep */
  read_outputs(fmu);
  gf_fmu_log(fmu, GF_FMU_OK, GF_FMU_LOG_EVENTS,
             "doStep to t = %.6f s: %" PRId32 " events, v = %.17g m/s, yaw rate = %.17g rad/s, winner %" PRId32,
             gf_fmu_time(fmu), n_events, fmu->outputs.forward_velocity, fmu->outputs.yaw_rate,
             fmu->outputs.winner);
  return GF_FMU_OK;
}

/* ---- FMU state ------------------------------------------------------------------------------------------ */

/* Little-endian writer/reader over a bounded buffer. */
typedef struct cursor {
  uint8_t *w;
  const uint8_t *r;
  size_t pos, size;
  int ok;
} cursor;

static void put(cursor *c, uint64_t x, int bytes) {
  if (c->pos + (size_t)bytes > c->size) {
    c->ok = 0;
    return;
  }
  for (int i = 0; i < bytes; i++) c->w[c->pos++] = (uint8_t)(x >> (8 * i));
}
static uint64_t get(cursor *c, int bytes) {
  uint64_t x = 0;
  if (c->pos + (size_t)bytes > c->size) {
    c->ok = 0;
    return 0;
  }
  for (int i = 0; i < bytes; i++) x |= (uint64_t)c->r[c->pos++] << (8 * i);
  return x;
}
static uint64_t f64_bits(double x) {
  uint64_t b;
  memcpy(&b, &x, sizeof b);
  return b;
}
static double bits_f64(uint64_t b) {
  double x;
  memcpy(&x, &b, sizeof x);
  return x;
}

static size_t header_size(int32_t count) {
  return 8 + 8 + 8 + 8 + 8 + 4 + 16 * (size_t)count + 8 + 8 + 4 + 4 + 8 + 4 + 4 * (size_t)POPULATIONS + 8;
}

gf_fmu_status gf_fmu_state_size(gf_fmu *fmu, size_t *size) {
  if (ensure_core(fmu) != GF_FMU_OK) return GF_FMU_ERROR;
  *size = header_size(fmu->count) + gf_state_size(fmu->model);
  return GF_FMU_OK;
}

gf_fmu_status gf_fmu_state_save(gf_fmu *fmu, uint8_t *buffer, size_t size) {
  size_t need;
  if (gf_fmu_state_size(fmu, &need) != GF_FMU_OK) return GF_FMU_ERROR;
  if (size < need) return LOG_ERROR(fmu, "FMU state buffer of %zu bytes is smaller than %zu", size, need);
  cursor c = {buffer, NULL, 0, size, 1};
  for (int i = 0; i < 7; i++) put(&c, (uint8_t)STATE_MAGIC[i], 1);
  put(&c, STATE_FORMAT, 1);
  put(&c, fmu->config_hash, 8);
  put(&c, fmu->capacity, 8);
  put(&c, (uint64_t)fmu->start_us, 8);
  put(&c, (uint64_t)fmu->time_us, 8);
  put(&c, (uint32_t)fmu->count, 4);
  for (int32_t k = 0; k < fmu->count; k++)
    for (int f = 0; f < GF_FMU_FIELDS; f++) put(&c, (uint32_t)fmu->field[f][k], 4);
  put(&c, f64_bits(fmu->outputs.forward_velocity), 8);
  put(&c, f64_bits(fmu->outputs.yaw_rate), 8);
  put(&c, (uint32_t)(int32_t)fmu->outputs.turning, 4);
  put(&c, (uint32_t)fmu->outputs.winner, 4);
  put(&c, f64_bits(fmu->outputs.ofi_rate_hz), 8);
  put(&c, POPULATIONS, 4);
  for (int p = 0; p < POPULATIONS; p++) put(&c, fmu->spikes[p], 4);
  size_t core = gf_state_size(fmu->model);
  put(&c, core, 8);
  if (!c.ok) return LOG_ERROR(fmu, "FMU state buffer too small");
  if (gf_state_save(fmu->model, fmu->data, buffer + c.pos, core) != GF_OK)
    return LOG_ERROR(fmu, "the SNN core could not save its state");
  return GF_FMU_OK;
}

/* Parses and checks the wrapper part; fills *parsed (a copy of the wrapper fields) and the core offset. */
typedef struct parsed_state {
  int64_t start_us, time_us;
  int32_t count;
  size_t events_at, core_at, core_size;
  gf_outputs outputs;
  uint32_t spikes[GF_FMU_MAX_POPULATIONS];
} parsed_state;

static gf_fmu_status parse_state(gf_fmu *fmu, const uint8_t *buffer, size_t size, parsed_state *s) {
  if (ensure_core(fmu) != GF_FMU_OK) return GF_FMU_ERROR;
  cursor c = {NULL, buffer, 0, size, 1};
  char magic[8] = {0};
  for (int i = 0; i < 7; i++) magic[i] = (char)get(&c, 1);
  uint64_t format = get(&c, 1);
  if (!c.ok || memcmp(magic, STATE_MAGIC, 7) != 0)
    return LOG_ERROR(fmu, "serialized FMU state of %zu bytes is not a GapFinderSNN state", size);
  if (format != STATE_FORMAT)
    return LOG_ERROR(fmu, "serialized FMU state has format %u, this FMU reads format %d", (unsigned)format,
                     STATE_FORMAT);
  uint64_t hash = get(&c, 8), capacity = get(&c, 8);
  if (c.ok && hash != fmu->config_hash)
    return LOG_ERROR(fmu, "FMU state was saved with other parameters (network, profile, seed or model parameters)");
  if (c.ok && capacity != fmu->capacity)
    return LOG_ERROR(fmu, "FMU state has events.capacity = %llu, this instance %zu", (unsigned long long)capacity,
                     fmu->capacity);
  s->start_us = (int64_t)get(&c, 8);
  s->time_us = (int64_t)get(&c, 8);
  s->count = (int32_t)get(&c, 4);
  if (!c.ok || s->count < 0 || (size_t)s->count > fmu->capacity)
    return LOG_ERROR(fmu, "serialized FMU state is truncated or has an invalid event count");
  s->events_at = c.pos;
  c.pos += 16 * (size_t)s->count;
  s->outputs.forward_velocity = bits_f64(get(&c, 8));
  s->outputs.yaw_rate = bits_f64(get(&c, 8));
  s->outputs.turning = (gf_turn)(int32_t)get(&c, 4);
  s->outputs.winner = (int32_t)get(&c, 4);
  s->outputs.ofi_rate_hz = bits_f64(get(&c, 8));
  uint64_t pops = get(&c, 4);
  if (c.ok && pops != POPULATIONS)
    return LOG_ERROR(fmu, "FMU state has %llu populations, this FMU %d", (unsigned long long)pops, POPULATIONS);
  for (int p = 0; p < POPULATIONS; p++) s->spikes[p] = (uint32_t)get(&c, 4);
  s->core_size = get(&c, 8);
  s->core_at = c.pos;
  if (!c.ok || s->core_size != gf_state_size(fmu->model) || s->core_at + s->core_size != size)
    return LOG_ERROR(fmu, "serialized FMU state has %zu bytes, expected %zu", size,
                     header_size(s->count) + gf_state_size(fmu->model));
  /* the FMU's times must be what its doStep calls can have made: within the range of communication points, and
   * the core at floor((time - start) / 0.1 ms) */
  const int64_t core_us = gf_state_time_us(fmu->model, buffer + s->core_at, s->core_size);
  const int64_t limit = (int64_t)(GF_FMU_MAX_TIME_S * 1e6);
  if (core_us < 0 || s->start_us < -limit || s->start_us > limit || s->time_us < s->start_us ||
      s->time_us > limit || (double)s->time_us - (double)s->start_us > GF_FMU_MAX_SPAN_US ||
      s->time_us - s->start_us - core_us < 0 || s->time_us - s->start_us - core_us >= GF_STEP_US)
    return LOG_ERROR(fmu, "serialized FMU state has inconsistent times: start %" PRId64 " us, time %" PRId64
                     " us, SNN core at %" PRId64 " us", s->start_us, s->time_us, core_us);
  return GF_FMU_OK;
}

gf_fmu_status gf_fmu_state_check(gf_fmu *fmu, const uint8_t *buffer, size_t size) {
  parsed_state s;
  return parse_state(fmu, buffer, size, &s);
}

gf_fmu_status gf_fmu_state_load(gf_fmu *fmu, const uint8_t *buffer, size_t size) {
  parsed_state s;
  if (parse_state(fmu, buffer, size, &s) != GF_FMU_OK) return GF_FMU_ERROR;
  char msg[GF_MSG_LEN] = "";
  if (gf_state_load(fmu->model, fmu->data, buffer + s.core_at, s.core_size, msg, sizeof msg) != GF_OK)
    return LOG_ERROR(fmu, "the SNN core refused the FMU state: %s", msg);
  fmu->start_us = s.start_us;
  fmu->time_us = s.time_us;
  fmu->count = s.count;
  cursor c = {NULL, buffer, s.events_at, size, 1};
  for (int32_t k = 0; k < s.count; k++)
    for (int f = 0; f < GF_FMU_FIELDS; f++) fmu->field[f][k] = (int32_t)(uint32_t)get(&c, 4);
  fmu->outputs = s.outputs;
  memcpy(fmu->spikes, s.spikes, sizeof fmu->spikes);
  gf_clear_spike_record(fmu->data); /* the spike list is not part of the state */
  fmu->restored = 1;
  return GF_FMU_OK;
}

gf_fmu_saved_state *gf_fmu_resize_state(gf_fmu_saved_state **slot, size_t size) {
  if (*slot && (*slot)->size == size) return *slot; /* an importer updating its state: no new 0.7 MB block */
  gf_fmu_saved_state *s = realloc(*slot, sizeof(gf_fmu_saved_state) + size);
  if (!s) return NULL;
  s->size = size;
  *slot = s;
  return s;
}
