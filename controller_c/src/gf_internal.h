/*
 * Internal structures of the SNN: the immutable model (populations with their propagators,
 * projections in compressed rows) and the mutable data (state, buffers, queues, random streams).
 * NEST's separation: Parameters and internal Variables live in gf_model, State and Buffers in gf_data.
 */
#ifndef GF_INTERNAL_H
#define GF_INTERNAL_H

#include "gapfinder/snn.h"
#include "gf_params.h"
#include "gf_rng.h"

#include <stdint.h>

enum {
  GF_MAX_POPS = 16, GF_MAX_PROJ = 48, GF_MAX_POISSON = 2, GF_PROP_TABLE = 256, GF_WHEEL = 64, GF_QUIET_STEPS = 1,
  GF_CALENDAR = 256 /* steps of a TDE population's spike calendar: a spike is planned less than this far ahead */
};

typedef enum gf_kind {
  GF_KIND_IAF = 0,      /* NEST iaf_psc_exp */
  GF_KIND_TDE_NEST = 1, /* NEST iaf_psc_exp_semd: latched, accumulating gain, drive I_T * m */
  GF_KIND_TDE_SPINN = 2 /* old sPyNNaker sEMD: latch m = I_F on trigger crossing, drive I_F + s*m*I_T */
} gf_kind;

/* Receptor channels. For the TDE the excitatory channel is the trigger and the inhibitory channel the
 * facilitation current (stored as a positive magnitude); for the SpiNNaker sEMD excitatory = facilitation. */
enum { GF_CH_EX = 0, GF_CH_IN = 1 };

typedef enum gf_pop_role {
  GF_ROLE_OTHER = 0, GF_ROLE_SPTC, GF_ROLE_WTA, GF_ROLE_MOT1, GF_ROLE_MOT2, GF_ROLE_OFI
} gf_pop_role;

typedef struct gf_pop {
  const char *name;
  int offset, size; /* global neuron range [offset, offset + size) */
  gf_kind kind;
  gf_pop_role role;
  /* internal variables (NEST's V_): propagators for one step h */
  double p22, p11ex, p11in, p20, p21ex, p21in;
  double e_l;                         /* mV */
  double theta, u_reset, u_init, i_e; /* relative to E_L */
  double gain_reset, semd_scale;      /* TDE kinds only */
  int32_t n_ref;
  int history;  /* steps of spike history kept for delayed projections (0 = none) */
  int hist_off; /* offset of this population's history in gf_data.hist_idx (entries) */
  /* multi-step propagators for k = 0..GF_PROP_TABLE steps (sleeping neurons, see gf_step.c) */
  double e22[GF_PROP_TABLE + 1], e11ex[GF_PROP_TABLE + 1], e11in[GF_PROP_TABLE + 1];
  double q21ex[GF_PROP_TABLE + 1], q21in[GF_PROP_TABLE + 1];
  double tau_m, tau_ex, tau_in, c_m;
  double peak_ex, peak_in; /* largest membrane response to a unit current of each channel (mV/pA) */
  /* from the reset potential: the least excitatory current (at the first free iteration) that reaches threshold at
   * some free iteration up to k, in the arithmetic of next_crossing (+inf: none; non-increasing in k) */
  double reset_need[GF_CALENDAR];
  double e11ex_ref; /* the trigger current's decay over the refractory period (as e_pow computes it) */
  int fold_span; /* iterations over which an inhibitory input is propagated back to a sleeper's stored state (absorb):
                    at most half the tables, so that its next propagation, which rebases it, stays in them, and
                    while the factors of the back propagation, 1 / e22 and 1 / e11in, stay below 20 */
  int refractory_sleep; /* a neuron sleeps through its refractory period (n_ref + 1 < GF_WHEEL) */
  int always_step;      /* no followers, no sleeping: stepwise, or rest is not quiet (V_th <= E_L) */
  int n_words;  /* words of the active bitmap */
  int word_off; /* offset into gf_data.active */
  int cal_off; /* TDE kinds that sleep: offset of the spike calendar (GF_CALENDAR rows of n_words) in gf_data.cal;
                  -1: none */
} gf_pop;

/* A projection: either sparse rows (per source neuron, global buffer index and weight) or a broadcast of
 * one weight from every source neuron to every target neuron (spec 3.4). */
typedef struct gf_proj {
  int src, tgt;  /* population indices */
  int delay;     /* steps, >= 1 */
  int broadcast; /* 1: w * (number of source spikes) to every target, channel ch */
  int convergent; /* sparse rows of one synapse each, all of weight `weight`, onto a smaller population: the spikes
                     of a step are counted per target and delivered once per target */
  int ch;
  double weight;    /* broadcast weight */
  int row_off;      /* sparse: rows start at model.row_start[row_off + local source] */
} gf_proj;

typedef struct gf_poisson {
  int tgt_pop, tgt_first, n; /* one source per target neuron tgt_first .. tgt_first + n - 1 */
  double weight;
  double p_zero;     /* e^-lambda: probability of no spike in one step */
  double p_some;     /* 1 - e^-lambda (as -expm1(-lambda)): probability of at least one */
  double log_p_zero; /* its logarithm (geometric gaps) */
  double lambda;
  int rng_off;       /* first stream in gf_data.rng */
  int n_words;       /* words of one calendar row (a bit per source) */
  int cal_off;       /* offset of its GF_CALENDAR calendar rows in gf_data.pois_cal */
} gf_poisson;

struct gf_model {
  gf_config cfg;
  double par[GF_MAX_PARAMS];
  int n_pops, n_neurons;
  gf_pop pop[GF_MAX_POPS];
  int n_proj;
  gf_proj proj[GF_MAX_PROJ];
  int n_poisson;
  gf_poisson poisson[GF_MAX_POISSON];
  int total_pois_words;
  int n_rng;
  /* sparse rows: for projection p and local source i the synapses are
   * syn_tgt/syn_w[row_start[p.row_off + i] .. row_start[p.row_off + i + 1]) */
  int32_t *row_start;
  int32_t *syn_tgt; /* global buffer index: channel * n_neurons + neuron */
  double *syn_w;
  long n_rows, n_syn, n_syn_table;
  /* projections leaving each population, in table order */
  int n_out[GF_MAX_POPS];
  int out[GF_MAX_POPS][GF_MAX_PROJ];
  /* camera and input */
  int cam_width, cam_height;
  int32_t *pixel_target; /* per pixel and polarity: global SPTC neuron (index 2*(y*w+x)+pol) */
  uint8_t *pop_of;       /* population of each neuron */
  uint8_t *word_pop;     /* population of each bitmap word (total_words) */
  int used_words;        /* words of a bitmap over the bitmap words (a wheel slot's summary) */
  int dvs_delay;
  int dc_window, dc_cap;
  double dc_amplitude;
  size_t event_capacity;
  int total_words, total_hist, total_cal_words;
  /* read-out */
  int pop_sptc, pop_wta, pop_mot1, pop_mot2, pop_ofi; /* -1 when absent */
  double rate_decay_slow, rate_decay_fast, rate_norm;
  int64_t turn_hold_steps;
  double spinn_turn_angle[64]; /* SpiNNaker: turn angle per WTA column (rad, left positive) */
  double quiet_tol;
  int stepwise; /* no followers: every neuron updated at every step */
};

/* A sleeper's plan. FIRE: its wake-up iteration is a predicted threshold crossing, where it fires without being
 * stepped, from the closed-form state (an iaf neuron on the wheel, a TDE neuron in its population's calendar).
 * NONE: it is stepped when woken. */
typedef enum gf_plan { GF_PLAN_NONE = 0, GF_PLAN_FIRE = 1 } gf_plan;

typedef enum gf_pending_kind { GF_PENDING_CAMERA = 0, GF_PENDING_SPIKE = 1 } gf_pending_kind;

typedef struct gf_pending {
  int64_t t_us;
  int64_t step;   /* iteration at which the input is read (derived from t_us and the kind) */
  double weight;  /* GF_PENDING_SPIKE only */
  int32_t target; /* camera: global SPTC neuron; spike: buffer index channel * n_neurons + neuron */
  uint32_t order; /* push order, for a stable sort (modulo 2^32: the queue's entries span far less) */
  int32_t kind;
} gf_pending;

/* A neuron's state: membrane (mV above rest), excitatory and inhibitory (TDE: facilitation) currents (pA), the TDE
 * kinds' gain and trigger current, refractory steps left; and the bookkeeping of the work skipping. */
typedef struct gf_cell {
  double u, iex, iin, m, itp;
  int64_t since;   /* a sleeper's state holds at the start of this iteration */
  int64_t wake_at; /* a sleeper's scheduled wake-up iteration (end of refractoriness), or GF_FOREVER */
  int32_t r;
  uint8_t quiet;   /* iaf: stepped updates without input in a row (sleeping is tried from GF_QUIET_STEPS on) */
  uint8_t plan;    /* what a sleeper does at its wake-up step (gf_plan, see gf_step.c) */
} gf_cell;
enum { GF_LINE = 64 }; /* cache line (bytes) */
_Static_assert(sizeof(gf_cell) == GF_LINE, "a neuron's state is one cache line");

struct gf_data {
  int64_t step; /* iterations done: current time = step * h */
  /* State (per neuron) */
  gf_cell *cell; /* one cache line per neuron: an update reads and writes most of its fields together */
  void *cell_block; /* the allocation holding `cell` */
  double *i0;       /* DC input (pA), apart: only stepped iaf updates read it */
  /* Buffers: next-slot accumulators, [channel * n_neurons + neuron] */
  double *buf;
  /* population reference neuron (state of every follower) and broadcast accumulators */
  double ref_u[GF_MAX_POPS], ref_iex[GF_MAX_POPS], ref_iin[GF_MAX_POPS];
  int32_t ref_r[GF_MAX_POPS];
  double bcast[GF_MAX_POPS][2];
  uint64_t *active; /* bit set: neuron has its own state; clear: it follows the reference */
  uint64_t *awake;  /* among the active: updated at every step; clear: asleep, state valid at `since` */
  uint64_t *wheel;  /* [GF_WHEEL][total_words]: neurons scheduled at iterations = slot (mod GF_WHEEL) */
  uint64_t *wheel_used; /* [GF_WHEEL][used_words]: the words of each slot that may hold entries (derived) */
  uint64_t *cal;     /* per TDE population and step (mod GF_CALENDAR): its sleepers of plan FIRE that fire then
                        (derived from plan and wake_at; rebuilt on load) */
  uint64_t *firing;  /* [total_words]: iaf sleepers of GF_PLAN_FIRE woken this step, fired by their population's
                        update (transient within a step, not state) */
  uint64_t *inbox;   /* [total_words]: iaf sleepers that cannot fire and hold buffered input for the next update,
                        which absorbs it without waking them (derived: rebuilt on load from the buffers) */
  int32_t wheel_n[GF_WHEEL]; /* entries per slot (an upper bound: stale entries count until seen) */
  int32_t n_active[GF_MAX_POPS];
  /* spikes of the current step (global indices) and the delayed-projection history */
  int32_t *spikes;
  int32_t n_spikes[GF_MAX_POPS];
  uint16_t *hist_idx;  /* [history slot][neuron] local indices of the spikes of that step */
  int32_t *hist_n;     /* [pop history slot] */
  int hist_n_off[GF_MAX_POPS];
  int hist_slots;
  /* Poisson streams */
  gf_rng *rng; /* model.n_rng streams: one per Poisson source, then the mode N subsampling stream */
  int64_t *pois_next; /* per source: iteration of its next spike */
  int32_t *pois_count;
  uint64_t *pois_cal; /* per group and step (mod GF_CALENDAR): the sources to look at then, each at its next spike or,
                         when that is further ahead, at the latest row (derived, rebuilt on load) */
  /* input queue */
  gf_pending *pending, *scratch;
  size_t n_pending, head;
  int pending_sorted;
  uint32_t push_order;
  /* mode N: the latest frame of the running DC window (targets of its events) */
  int64_t frame_t_us;
  int32_t *frame_target;
  size_t frame_n;
  uint8_t *dc_next; /* scratch of the DC window switch (not state) */
  int32_t *hits, *hit_list; /* scratch of a convergent projection's routing: spikes per target buffer index (zero
                               between uses) and the targets hit (not state) */
  /* read-out */
  int64_t last_mot1, last_mot2; /* stamp (iteration end) of the last spike, or INT64_MIN/2 */
  double rate_slow, rate_fast;
  int32_t winner;
  int64_t spinn_turn_end;
  double spinn_yaw;
  uint32_t counts[GF_MAX_POPS];
  /* spike record (not part of the saved state) */
  gf_spike *rec;
  size_t rec_cap, rec_n, rec_lost;
};

#define GF_NEVER (INT64_MIN / 4)
#define GF_FOREVER (INT64_MAX / 4)

/* The step at which a queued input is read: camera events after dvs_delay (mode E) or at their
 * stamp (mode N frame collection); direct spikes at their stamp (delay 0.1 ms). */
int64_t gf_pending_step(const gf_model *m, const gf_pending *p);

/* Give a follower its own state (a copy of the reference), or wake a sleeper: its state then holds at
 * the start of iteration `at`. */
void gf_materialise(const gf_model *m, gf_data *d, int pi, int32_t g, int64_t at);
/* The state of sleeper g (active, not awake) of population p at the start of iteration `at` (>= its `since`). */
void gf_sleeper_state(const gf_pop *p, const gf_data *d, int32_t g, int64_t at, double *u, double *iex, double *iin,
                      double *gain, double *itp, int32_t *r);
/* Rebuild what is derived from the saved state (after loading one): the spike calendars from the plans (clears
 * plans a save cannot hold) and the inbox from the buffers of sleepers. */
void gf_derived_rebuild(const gf_model *m, gf_data *d);
/* Membrane response over a span h (ms) to a unit exponential current (spec 1.2; singular case included). */
double gf_propagator_21(double tau_syn, double tau_m, double c_m, double h);
/* The multi-step propagators and response peaks of a population. */
void gf_pop_tables(gf_pop *p);

/* Rebuild the Poisson calendar from every source's next spike. */
void gf_poisson_plan(const gf_model *m, gf_data *d);
/* Draw every Poisson source's first spike (after seeding). */
void gf_poisson_start(const gf_model *m, gf_data *d);

#endif
