/*
 * gapfinder/snn.h -- the gap-finding spiking neural network of "Finding the Gap" (Schoepe et al.)
 * as a portable C11 library: exact iaf_psc_exp integration at h = 0.1 ms, TDE (sEMD) neurons,
 * inverse soft WTA, motor populations, optic-flow integrator.
 *
 * Structure (after MuJoCo's C API): an immutable gf_model (parameters, connectivity, propagators)
 * built once from a gf_config, and a mutable gf_data (membranes, currents, ring buffers, PRNG)
 * created from a model. All memory is allocated by the create functions; nothing allocates in
 * gf_push_events / gf_advance. No global state, no OS calls.
 *
 * Time is an int64 count of microseconds of simulated time everywhere in the API.
 * Every function that can fail returns a gf_status and, where it takes (msg, msg_len), writes a
 * one-line message naming the offending field and value (msg may be NULL).
 */
#ifndef GAPFINDER_SNN_H
#define GAPFINDER_SNN_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define GF_STEP_US 100 /* SNN resolution h = 0.1 ms */
#define GF_MSG_LEN 256 /* recommended size of message buffers */

typedef enum gf_status {
  GF_OK = 0,
  GF_ERR_PARAM = 1, /* a configuration value is out of range or unknown */
  GF_ERR_EVENT = 2, /* an event has bad coordinates, polarity or time, or the event buffer is full */
  GF_ERR_TIME = 3,  /* advance to a time before the current time */
  GF_ERR_SIZE = 4,  /* a buffer is too small, or a state buffer has the wrong size or format */
  GF_ERR_NOMEM = 5, /* allocation failed at creation */
  GF_ERR_ARG = 6    /* a NULL pointer or otherwise invalid argument */
} gf_status;

typedef enum gf_network {
  GF_NETWORK_NEST = 0,     /* full NRP/NEST network of the paper's tables */
  GF_NETWORK_SPINNAKER = 1 /* simplified real-robot network (128x128 input, ON/OFF pathways) */
} gf_network;

typedef enum gf_profile {
  GF_PROFILE_PAPER = 0,  /* "P": the paper's tables (nA read as x1000 pA) */
  GF_PROFILE_AUTHORS = 1 /* "A": values of the authors' published code */
} gf_profile;

typedef enum gf_input_mode {
  GF_INPUT_EVENTS = 0, /* "E": every event is a 1 pA spike into its SPTC macropixel */
  GF_INPUT_DC = 1      /* "N": the NRP's DC injection, 1 pA per active macropixel for a 20 ms step */
} gf_input_mode;

typedef enum gf_turn { GF_TURN_RIGHT = -1, GF_TURN_NONE = 0, GF_TURN_LEFT = 1 } gf_turn;

/* ---- Parameters -------------------------------------------------------------------------------
 * Every numeric model parameter (each table value, each study knob) is one entry of a table with a
 * name, a unit, a valid range and a description. The table is the single source of truth: the
 * FMU builds its parameter variables from it. gf_config holds one value per entry. */
typedef struct gf_param_info {
  const char *name;        /* e.g. "tau_fac", "n_connect", "poisson_rate" */
  const char *unit;        /* SI-like unit string as used in the FMU, e.g. "ms", "pA", "Hz", "1" */
  double min, max;         /* inclusive valid range */
  int is_integer;          /* value must be integral */
  const char *description; /* one sentence */
} gf_param_info;

int gf_param_count(void);
const gf_param_info *gf_param(int index); /* NULL when out of range */
int gf_param_index(const char *name);     /* -1 when unknown */

#define GF_MAX_PARAMS 128

typedef struct gf_config {
  gf_network network;
  gf_profile profile;
  gf_input_mode input_mode;
  uint64_t seed;                /* seeds every random stream (Poisson sources) */
  double value[GF_MAX_PARAMS];  /* indexed like the parameter table */
} gf_config;

/* Defaults of a network and profile (the model spec's recommended answers). */
gf_status gf_config_init(gf_config *cfg, gf_network network, gf_profile profile);
gf_status gf_config_set(gf_config *cfg, const char *name, double value, char *msg, size_t msg_len);
gf_status gf_config_get(const gf_config *cfg, const char *name, double *value);
gf_status gf_config_validate(const gf_config *cfg, char *msg, size_t msg_len);

/* ---- Model and data ---------------------------------------------------------------------------- */
typedef struct gf_model gf_model; /* immutable after creation; may be shared by many gf_data */
typedef struct gf_data gf_data;   /* the mutable state of one running network */

gf_status gf_model_create(const gf_config *cfg, gf_model **model, char *msg, size_t msg_len);
void gf_model_free(gf_model *model);
gf_status gf_data_create(const gf_model *model, gf_data **data);
void gf_data_free(gf_data *data);
/* Back to t = 0: initial membranes, empty buffers, PRNG re-seeded from the configuration's seed. */
void gf_reset(const gf_model *model, gf_data *data);

/* ---- Stepping ---------------------------------------------------------------------------------- */
typedef struct gf_event {
  int32_t x, y;     /* pixel, 0..width-1 left->right, 0..height-1 top->bottom */
  int32_t polarity; /* 1 = ON (brightness increase), 0 = OFF */
  int64_t t_us;     /* absolute event time; must be >= gf_time_us(data) */
} gf_event;

/* Queue camera events (any order); each becomes input at the SNN step ceil(t_us / GF_STEP_US).
 * All-or-nothing: on error nothing is queued. Capacity: gf_event_capacity(model) pending events. */
gf_status gf_push_events(const gf_model *model, gf_data *data, const gf_event *events, size_t n,
                         char *msg, size_t msg_len);
size_t gf_event_capacity(const gf_model *model);
/* Advance to t_us, rounded down to the 0.1 ms grid. Spike counts restart at every call. */
gf_status gf_advance(const gf_model *model, gf_data *data, int64_t t_us);
int64_t gf_time_us(const gf_data *data); /* current time (a multiple of GF_STEP_US) */

typedef struct gf_outputs {
  double forward_velocity; /* commanded forward velocity [m/s] */
  double yaw_rate;         /* commanded yaw rate [rad/s], positive = left */
  gf_turn turning;
  int32_t winner;          /* WTA column of the last WTA spike in the last advance, -1 if none */
  double ofi_rate_hz;      /* optic-flow-integrator rate estimate [Hz] */
} gf_outputs;

void gf_get_outputs(const gf_model *model, const gf_data *data, gf_outputs *out);

/* Populations: names (e.g. "SPTC", "TDE_LR", "WTA"), sizes and spike counts of the last advance. */
int gf_population_count(const gf_model *model);
const char *gf_population_name(const gf_model *model, int population);
int gf_population_size(const gf_model *model, int population);
void gf_spike_counts(const gf_model *model, const gf_data *data, uint32_t *counts /* [population_count] */);

/* Optional spike record of the next advance calls into a caller buffer (NULL, 0 disables).
 * Spikes beyond the capacity are counted, not written. */
typedef struct gf_spike {
  int64_t t_us;
  int32_t population;
  int32_t neuron;
} gf_spike;
void gf_record_spikes(gf_data *data, gf_spike *buffer, size_t capacity);
size_t gf_recorded_spikes(const gf_data *data, size_t *lost);
void gf_clear_spike_record(gf_data *data);

/* ---- Network size ------------------------------------------------------------------------------ */
int gf_neuron_count(const gf_model *model);  /* excluding inputs and Poisson sources */
long gf_synapse_count(const gf_model *model); /* as connections of the tables, before population sums */

/* ---- Probing (tests, studies): direct input into one neuron and its state --------------------- */
/* Queue one input spike of weight w (pA) into neuron `neuron` of `population`, read at the SNN step
 * ceil(t_us / GF_STEP_US) like a NEST spike_generator spike with delay 0.1 ms. Channel: for iaf_psc_exp
 * neurons the sign of w decides (0 = excitatory, 1 = inhibitory must match it); for TDE populations
 * channel 0 = trigger, 1 = facilitator, w > 0. Shares the event queue (capacity, all-or-nothing). */
gf_status gf_inject_spike(const gf_model *model, gf_data *data, int population, int neuron, int channel,
                          double weight, int64_t t_us, char *msg, size_t msg_len);
/* Set a constant current (pA) into one neuron from the next step on (NEST dc_generator; 0 removes it). */
gf_status gf_set_current(const gf_model *model, gf_data *data, int population, int neuron, double current);
/* Membrane potential V_m (mV, absolute), synaptic currents (pA; TDE: trigger, facilitation) and gain. */
typedef struct gf_neuron_state {
  double v_m, i_ex, i_in, gain;
  int32_t refractory_steps;
} gf_neuron_state;
gf_status gf_neuron(const gf_model *model, const gf_data *data, int population, int neuron,
                    gf_neuron_state *state);

/* ---- State save / restore ---------------------------------------------------------------------- */
/* A versioned, pointer-free, little-endian byte layout; restoring gives a bit-identical continuation. */
size_t gf_state_size(const gf_model *model);
gf_status gf_state_save(const gf_model *model, const gf_data *data, uint8_t *buffer, size_t size);
gf_status gf_state_load(const gf_model *model, gf_data *data, const uint8_t *buffer, size_t size,
                        char *msg, size_t msg_len);
/* The simulated time [us] a state image of this model holds (its header only: size, format, version,
 * configuration), or -1 if it is not one; gf_state_load still checks the whole image. */
int64_t gf_state_time_us(const gf_model *model, const uint8_t *buffer, size_t size);

#ifdef __cplusplus
}
#endif
#endif /* GAPFINDER_SNN_H */
