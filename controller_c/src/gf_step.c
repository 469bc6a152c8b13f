/*
 * Stepping: input queue, one global step (spec 3.5), motor read-out (spec 4).
 *
 * Work skipping, exact: every population has a reference neuron that receives only the population's
 * broadcast inputs (spec 3.4). A neuron without input of its own has, bit for bit, the reference's
 * state and is not stored ("follower"). A local input makes it an individual (state copied from the
 * reference); an individual whose state returns to the reference's (within quiet_tolerance, 0 = exactly)
 * becomes a follower again. With populations at rest the reference is at rest and costs nothing.
 *
 * Sleeping, exact in arithmetic (not bit for bit): an individual is not updated while, without new
 * input, it either cannot reach threshold at all, is refractory, or will first reach it at a step known
 * in closed form (next_crossing); a 64-slot wheel wakes it at that step (a TDE's planned spike: its
 * population's 256-step spike calendar). Its state stays valid at step `since` and is advanced with multi-step
 * propagators when an input, a broadcast, the wheel or a probe needs it. `stepwise` = 1 turns followers and
 * sleeping off (the reference path).
 */
#include "gf_internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* The neuron kind is a constant inside each population's loop: the per-neuron functions are inlined with it
 * so that the branches on the kind disappear from the per-spike path. */
#if defined(__GNUC__) || defined(__clang__)
#define GF_INLINE inline __attribute__((always_inline))
#else
#define GF_INLINE inline
#endif

static inline int ctz64(uint64_t x) {
#if defined(__GNUC__) || defined(__clang__)
  return __builtin_ctzll(x);
#else
  int n = 0;
  while (!(x & 1)) {
    x >>= 1;
    ++n;
  }
  return n;
#endif
}

/* ---- followers and individuals ---------------------------------------------------------------- */

static inline int64_t min64(int64_t a, int64_t b) { return a < b ? a : b; }

/* Wheel slot of an iteration (iterations are never negative). */
static inline size_t wheel_slot(int64_t step) { return (size_t)((uint64_t)step % GF_WHEEL); }

static inline double e_pow(const double *table, double tau, int64_t k) {
  return k <= GF_PROP_TABLE ? table[k] : exp(-(double)k * (GF_STEP_US * 1e-3) / tau);
}

static inline double q_pow(const double *table, double tau_syn, double tau_m, double c_m, int64_t k) {
  return k <= GF_PROP_TABLE ? table[k] : gf_propagator_21(tau_syn, tau_m, c_m, (double)k * (GF_STEP_US * 1e-3));
}

static GF_INLINE double e_at(int in_table, const double *table, double tau, int64_t k) {
  return in_table ? table[k] : e_pow(table, tau, k);
}

static GF_INLINE double q_at(int in_table, const double *table, double tau_syn, double tau_m, double c_m, int64_t k) {
  return in_table ? table[k] : q_pow(table, tau_syn, tau_m, c_m, k);
}

/* k iterations without input in closed form: refractory iterations hold u; the TDE gain is constant
 * until the trigger current has decayed below gain_reset (then cleared); drives are exponential currents. */
static GF_INLINE void propagate_span(const gf_pop *p, gf_kind kind, int in_table, double *u, double *iex, double *iin,
                                     double *gain, double *itp, int32_t *r, int64_t k) {
  const double it0 = *iex, fac0 = *iin;
  const int64_t held = min64(*r, k);
  *r -= (int32_t)held;
  const int64_t free_k = k - held;
  const double ex_h = it0 * e_at(in_table, p->e11ex, p->tau_ex, held), in_h = fac0 * e_at(in_table, p->e11in, p->tau_in, held);
  if (kind == GF_KIND_IAF) {
    if (free_k > 0)
      *u = e_at(in_table, p->e22, p->tau_m, free_k) * *u + q_at(in_table, p->q21ex, p->tau_ex, p->tau_m, p->c_m, free_k) * ex_h +
           q_at(in_table, p->q21in, p->tau_in, p->tau_m, p->c_m, free_k) * in_h;
  } else {
    /* first iteration whose trigger current is below gain_reset clears the gain */
    int64_t clear = k + 1; /* beyond this propagation unless the trigger current falls below the reset */
    if (*gain != 0 && it0 * e_at(in_table, p->e11ex, p->tau_ex, k - 1) < p->gain_reset)
      clear = it0 < p->gain_reset ? 0 : (int64_t)(log(it0 / p->gain_reset) * p->tau_ex / (GF_STEP_US * 1e-3)) + 1;
    const double scale = kind == GF_KIND_TDE_SPINN ? p->semd_scale : 1.0;
    if (free_k > 0) {
      const int64_t driven = *gain != 0 ? (clear > held ? min64(k, clear) - held : 0) : 0;
      double v = *u;
      if (driven > 0)
        v = e_at(in_table, p->e22, p->tau_m, driven) * v +
            q_at(in_table, p->q21ex, p->tau_ex, p->tau_m, p->c_m, driven) * (scale * *gain * ex_h);
      v *= e_at(in_table, p->e22, p->tau_m, free_k - driven);
      if (kind == GF_KIND_TDE_SPINN) v += q_at(in_table, p->q21in, p->tau_in, p->tau_m, p->c_m, free_k) * in_h;
      *u = v;
    }
    if (*gain != 0 && clear <= k - 1) *gain = 0;
    *itp = it0 * e_at(in_table, p->e11ex, p->tau_ex, k - 1);
  }
  *iex = it0 * e_at(in_table, p->e11ex, p->tau_ex, k);
  *iin = fac0 * e_at(in_table, p->e11in, p->tau_in, k);
}

/* in_table: every span of this propagation is at most k <= GF_PROP_TABLE steps long (the usual case) */
static GF_INLINE void propagate(const gf_pop *p, gf_kind kind, double *u, double *iex, double *iin, double *gain,
                                double *itp, int32_t *r, int64_t k) {
  if (k <= 0) return;
  if (k <= GF_PROP_TABLE) propagate_span(p, kind, 1, u, iex, iin, gain, itp, r, k);
  else propagate_span(p, kind, 0, u, iex, iin, gain, itp, r, k);
}

void gf_sleeper_state(const gf_pop *p, const gf_data *d, int32_t g, int64_t at, double *u, double *iex, double *iin,
                      double *gain, double *itp, int32_t *r) {
  const gf_cell *c = &d->cell[g];
  *u = c->u, *iex = c->iex, *iin = c->iin, *gain = c->m, *itp = c->itp, *r = c->r;
  propagate(p, p->kind, u, iex, iin, gain, itp, r, at - c->since);
}

/* The calendar word of TDE neuron g (local index j) at iteration `step`: its planned spikes (see settle). */
static inline uint64_t *cal_word(const gf_pop *p, gf_data *d, int64_t step, int j) {
  return &d->cal[p->cal_off + (size_t)((uint64_t)step % GF_CALENDAR) * (size_t)p->n_words + (size_t)(j >> 6)];
}

/* An individual asleep for good (no wheel entry): an iaf one absorbs its inputs (absorb). */
static inline int asleep_for_good(const gf_data *d, size_t wi, uint64_t bit, int32_t g) {
  return (d->active[wi] & ~d->awake[wi] & bit) && d->cell[g].wake_at == GF_FOREVER;
}

void gf_derived_rebuild(const gf_model *m, gf_data *d) {
  memset(d->cal, 0, (size_t)m->total_cal_words * sizeof *d->cal);
  memset(d->inbox, 0, (size_t)m->total_words * sizeof *d->inbox);
  memset(d->wheel_used, 0, (size_t)GF_WHEEL * (size_t)m->used_words * sizeof *d->wheel_used);
  for (int s = 0; s < GF_WHEEL; ++s)
    for (int w = 0; w < m->total_words; ++w)
      if (d->wheel[(size_t)s * (size_t)m->total_words + (size_t)w])
        d->wheel_used[(size_t)s * (size_t)m->used_words + (size_t)(w >> 6)] |= 1ULL << (w & 63);
  for (int pi = 0; pi < m->n_pops; ++pi) {
    const gf_pop *p = &m->pop[pi];
    for (int j = 0; j < p->size; ++j) {
      const int32_t g = p->offset + j;
      gf_cell *c = &d->cell[g];
      const uint64_t bit = 1ULL << (j & 63);
      const int asleep = (d->active[p->word_off + (j >> 6)] & bit) && !(d->awake[p->word_off + (j >> 6)] & bit);
      if (p->kind == GF_KIND_IAF && asleep_for_good(d, (size_t)(p->word_off + (j >> 6)), bit, g) &&
          (d->buf[g] != 0 || d->buf[m->n_neurons + g] != 0))
        d->inbox[p->word_off + (j >> 6)] |= bit;
      if (c->plan == GF_PLAN_NONE) continue;
      /* only what a save can hold: an asleep neuron at a crossing planned after its last update (a TDE's less than
       * GF_CALENDAR steps ahead) */
      const int64_t ahead = c->wake_at - (c->since - 1);
      const int sound = asleep && c->since >= 1 && c->wake_at != GF_FOREVER;
      if (sound && p->cal_off >= 0 && ahead < GF_CALENDAR) *cal_word(p, d, c->wake_at, j) |= bit;
      else if (!(sound && p->kind == GF_KIND_IAF)) c->plan = GF_PLAN_NONE;
    }
  }
}

static GF_INLINE void wake_kind(const gf_model *m, gf_data *d, int pi, gf_kind kind, int32_t g, int64_t at) {
  gf_cell *c = &d->cell[g];
  const gf_pop *p = &m->pop[pi];
  const int j = g - p->offset;
  propagate(p, kind, &c->u, &c->iex, &c->iin, &c->m, &c->itp, &c->r, at - c->since);
  if (c->plan == GF_PLAN_FIRE) {
    if (kind == GF_KIND_IAF) d->firing[p->word_off + (j >> 6)] &= ~(1ULL << (j & 63));
    else *cal_word(p, d, c->wake_at, j) &= ~(1ULL << (j & 63));
  }
  c->plan = GF_PLAN_NONE;
  d->awake[p->word_off + (j >> 6)] |= 1ULL << (j & 63);
  c->wake_at = GF_FOREVER;
}

static inline void wake(const gf_model *m, gf_data *d, int pi, int32_t g, int64_t at) {
  wake_kind(m, d, pi, m->pop[pi].kind, g, at);
}

/* Put an individual to sleep after its update of the current step: until an input (forever) or until
 * step wake_at (on the wheel, less than GF_WHEEL steps ahead). */
static inline void sleep_until(const gf_model *m, gf_data *d, const gf_pop *p, uint64_t *awake, int b, int32_t g,
                               int64_t wake_at) {
  gf_cell *c = &d->cell[g];
  *awake &= ~(1ULL << b);
  c->since = d->step + 1;
  c->wake_at = wake_at;
  if (wake_at != GF_FOREVER) {
    const int j = g - p->offset, w = p->word_off + (j >> 6);
    d->wheel[wheel_slot(wake_at) * (size_t)m->total_words + (size_t)w] |= 1ULL << (j & 63);
    d->wheel_used[wheel_slot(wake_at) * (size_t)m->used_words + (size_t)(w >> 6)] |= 1ULL << (w & 63);
    d->wheel_n[wheel_slot(wake_at)]++;
  }
}

/* The sleepers of word wi of population pi scheduled for this step; returns the entries kept for a later turn. */
static GF_INLINE int32_t wake_scheduled_word(const gf_model *m, gf_data *d, int pi, gf_kind kind, uint64_t *slot,
                                             int wi) {
  const int64_t n = d->step;
  int32_t kept = 0;
  const gf_pop *p = &m->pop[pi];
  uint64_t bits = slot[p->word_off + wi];
  while (bits) {
    const int b = ctz64(bits);
    bits &= bits - 1;
    const int32_t g = p->offset + wi * 64 + b;
    gf_cell *c = &d->cell[g];
    const int asleep = !((d->awake[p->word_off + wi] >> b) & 1) && ((d->active[p->word_off + wi] >> b) & 1);
    /* a TDE of plan FIRE fires from the calendar: a wheel entry left from an earlier sleep is stale */
    if (asleep && c->wake_at == n && !(kind != GF_KIND_IAF && c->plan == GF_PLAN_FIRE)) {
      if (c->plan == GF_PLAN_FIRE) d->firing[p->word_off + wi] |= 1ULL << b; /* fired by the update */
      else wake_kind(m, d, pi, kind, g, n);
    } else if (asleep && c->wake_at > n && c->wake_at != GF_FOREVER &&
               wheel_slot(c->wake_at) == wheel_slot(n)) {
      ++kept;
      continue; /* scheduled for a later turn of the wheel */
    }
    slot[p->word_off + wi] &= ~(1ULL << b);
  }
  return kept;
}

/* Wake the sleepers scheduled for this step (end of refractoriness or a predicted threshold crossing). */
static void wake_scheduled(const gf_model *m, gf_data *d) {
  const int64_t n = d->step;
  if (d->wheel_n[wheel_slot(n)] == 0) return;
  int32_t kept = 0;
  uint64_t *slot = d->wheel + wheel_slot(n) * (size_t)m->total_words;
  uint64_t *used = d->wheel_used + wheel_slot(n) * (size_t)m->used_words;
  for (int ui = 0; ui < m->used_words; ++ui)
    for (uint64_t words = used[ui]; words; words &= words - 1) {
      const int w = ui * 64 + ctz64(words), pi = m->word_pop[w], wi = w - m->pop[pi].word_off;
      switch (m->pop[pi].kind) {
      case GF_KIND_IAF: kept += wake_scheduled_word(m, d, pi, GF_KIND_IAF, slot, wi); break;
      case GF_KIND_TDE_NEST: kept += wake_scheduled_word(m, d, pi, GF_KIND_TDE_NEST, slot, wi); break;
      case GF_KIND_TDE_SPINN: kept += wake_scheduled_word(m, d, pi, GF_KIND_TDE_SPINN, slot, wi); break;
      }
      if (!slot[w]) used[ui] &= ~(1ULL << (w & 63));
    }
  d->wheel_n[wheel_slot(n)] = kept;
}

static inline void materialise(const gf_model *m, gf_data *d, int pi, int32_t g, int64_t at) {
  gf_cell *c = &d->cell[g];
  const gf_pop *p = &m->pop[pi];
  const int j = g - p->offset;
  uint64_t *w = &d->active[p->word_off + (j >> 6)];
  const uint64_t bit = 1ULL << (j & 63);
  if (*w & bit) {
    if (!(d->awake[p->word_off + (j >> 6)] & bit)) wake(m, d, pi, g, at);
    return;
  }
  *w |= bit;
  d->awake[p->word_off + (j >> 6)] |= bit;
  d->n_active[pi]++;
  c->quiet = 0;
  c->u = d->ref_u[pi];
  c->iex = d->ref_iex[pi];
  c->iin = d->ref_iin[pi];
  c->r = d->ref_r[pi];
}

void gf_materialise(const gf_model *m, gf_data *d, int pi, int32_t g, int64_t at) { materialise(m, d, pi, g, at); }

/* Sleep test after a stepped update: no threshold crossing is possible before the next input. */
static inline int may_sleep(const gf_pop *p, double u, double drive_ex, double drive_in) {
  const double bound = (u > 0 ? u : 0) + drive_ex * p->peak_ex + drive_in * p->peak_in;
  return bound < p->theta - 1e-9 * (1 + (p->theta > 0 ? p->theta : -p->theta));
}

enum { GF_NEVER_FIRES = 0, GF_FIRES_AT = 1, GF_UNKNOWN = 2 };

/* Membrane value after k free iterations from u0 with a single exponential current i0 through kernel q. */
static inline double free_u(const gf_pop *p, const double *q, double tau_syn, double u0, double i0, int64_t k) {
  return e_pow(p->e22, p->tau_m, k) * u0 + q_pow(q, tau_syn, p->tau_m, p->c_m, k) * i0;
}

/* When does a neuron without further input fire? Applicable when its drive is one exponential current
 * (iaf with tau_ex = tau_in; NEST TDE: m * I_T; SpiNNaker sEMD with equal time constants). The free
 * trajectory u0 e^(-t/tau_m) + i K(t) has at most one extremum (t* in closed form), so the first grid
 * step at or above threshold is found by bisection on [1, t_star / h]; *fire = iteration index (counted from
 * the next iteration) of the threshold crossing. hint > 1: the caller knows that no free iteration before
 * number `hint` reaches threshold (the search starts there). */
static GF_INLINE int next_crossing(const gf_pop *p, gf_kind kind, double u, double iex, double iin, double gain, int32_t r,
                                   int64_t hint, int64_t *fire) {
  const double *q;
  double tau_s, cur;
  int tde_gain = 0, bound_only = 0;
  if (kind == GF_KIND_IAF) {
    q = p->q21ex, tau_s = p->tau_ex, cur = iex + iin;
    /* two time constants: the excitatory part alone bounds the trajectory from above (inhibition only
     * lowers it), which settles "never"; a crossing time is then only known without inhibition */
    if (p->tau_ex != p->tau_in) cur = iex > 0 ? iex : 0, bound_only = iin != 0;
  } else if (kind == GF_KIND_TDE_NEST) {
    q = p->q21ex, tau_s = p->tau_ex, cur = gain * iex, tde_gain = gain != 0;
  } else if (gain == 0) {
    q = p->q21in, tau_s = p->tau_in, cur = iin;
  } else {
    if (p->tau_ex != p->tau_in) return GF_UNKNOWN;
    q = p->q21ex, tau_s = p->tau_ex, cur = iin + p->semd_scale * gain * iex, tde_gain = 1;
  }
  const double theta = p->theta;
  if (theta <= 0 || u >= theta) return GF_UNKNOWN;
  const double i_h = cur * e_pow(kind == GF_KIND_IAF || tau_s == p->tau_ex ? p->e11ex : p->e11in, tau_s, r);
  if (i_h <= 0) return GF_NEVER_FIRES; /* u only relaxes towards rest, which is below threshold */
  const double *peak = q == p->q21ex ? &p->peak_ex : &p->peak_in;
  const double margin = 1e-9 * (1 + theta);
  if ((u > 0 ? u : 0) + i_h * *peak < theta - margin) return GF_NEVER_FIRES; /* cheap bound first */
  if (bound_only) {
    if (free_u(p, q, tau_s, u, i_h, 1) >= theta) return GF_UNKNOWN;
  } else if (hint <= 1 && free_u(p, q, tau_s, u, i_h, 1) >= theta) { /* the usual case inside a burst */
    *fire = r;
    goto check_gain;
  }
  double t_star;
  if (tau_s == p->tau_m) {
    t_star = p->tau_m - u * p->c_m / i_h;
  } else {
    const double c = i_h * tau_s * p->tau_m / ((p->tau_m - tau_s) * p->c_m);
    const double x = (u + c) * tau_s / (c * p->tau_m);
    if (!(x > 0)) return GF_NEVER_FIRES;
    t_star = log(x) / (1 / p->tau_m - 1 / tau_s);
  }
  const double h = GF_STEP_US * 1e-3;
  if (!(t_star > 0)) return GF_NEVER_FIRES;
  if (t_star > 1e6) return GF_UNKNOWN;
  int64_t hi = (int64_t)(t_star / h); /* floor: t_star > 0 */
  const double at_floor = hi >= 1 ? free_u(p, q, tau_s, u, i_h, hi) : u;
  int64_t k;
  if (!bound_only && at_floor >= theta) {
    /* increasing on [1, hi], below threshold at 1 (checked above): the first step at threshold, searched
     * from the low end with doubling strides (inside a burst it is a few steps away), then by bisection */
    int64_t lo = hint > 2 ? (hint < hi ? hint : hi) : 2, stride = 1;
    while (lo < hi) {
      const int64_t probe = lo + stride - 1;
      if (probe >= hi) break;
      if (free_u(p, q, tau_s, u, i_h, probe) >= theta) {
        hi = probe;
        break;
      }
      lo = probe + 1;
      stride *= 2;
    }
    while (lo < hi) {
      const int64_t mid = lo + (hi - lo) / 2;
      if (free_u(p, q, tau_s, u, i_h, mid) >= theta) hi = mid;
      else lo = mid + 1;
    }
    k = hi;
  } else {
    const double at_ceil = free_u(p, q, tau_s, u, i_h, hi + 1);
    if (bound_only || at_ceil < theta)
      return (at_floor < theta - margin && at_ceil < theta - margin) ? GF_NEVER_FIRES : GF_UNKNOWN;
    k = hi + 1;
  }
  *fire = r + k - 1;
check_gain:
  /* a TDE whose gain is cleared before that iteration stops being driven: fall back */
  if (tde_gain && iex * e_pow(p->e11ex, p->tau_ex, *fire) < p->gain_reset) return GF_UNKNOWN;
  return GF_FIRES_AT;
}

/* A TDE sleeper's state, stored after the current step, is valid from the next one; its spike `fire` + 1 iterations
 * ahead (less than GF_CALENDAR - 1) goes into its population's calendar. */
static inline void calendar_spike(gf_data *d, const gf_pop *p, int32_t g, int64_t fire) {
  gf_cell *c = &d->cell[g];
  c->since = d->step + 1;
  c->wake_at = d->step + 1 + fire;
  *cal_word(p, d, c->wake_at, g - p->offset) |= 1ULL << ((g - p->offset) & 63);
}

/* A TDE individual, after its update of the current step, sleeps until its planned spike (off the wheel). */
static inline void plan_spike(gf_data *d, const gf_pop *p, uint64_t *awake, int b, int32_t g, int64_t fire) {
  *awake &= ~(1ULL << b);
  d->cell[g].plan = GF_PLAN_FIRE;
  calendar_spike(d, p, g, fire);
}

/* From the reset potential with current i_h > 0 at the first free iteration: the first free iteration at which the
 * membrane reaches threshold, decided as next_crossing decides it (reset_need); 0: none below GF_CALENDAR. The
 * search starts at `from`, which no earlier crossing precedes (a train's currents only fall), with doubling strides
 * (in a train the next crossing is at most a few iterations later), then by bisection. */
static inline int64_t reset_crossing(const gf_pop *p, double i_h, int64_t from) {
  const double *need = p->reset_need;
  int64_t lo = from > 1 ? from : 1;
  if (lo >= GF_CALENDAR) return 0;
  if (need[lo] <= i_h) return lo;
  int64_t hi = lo + 1;
  for (int64_t stride = 1; hi < GF_CALENDAR && need[hi] > i_h; stride *= 2) lo = hi, hi = lo + stride;
  if (hi >= GF_CALENDAR) {
    hi = GF_CALENDAR - 1;
    if (need[hi] > i_h) return 0;
  }
  while (hi - lo > 1) { /* need[lo] > i_h >= need[hi] */
    const int64_t mid = lo + (hi - lo) / 2;
    if (need[mid] <= i_h) hi = mid;
    else lo = mid;
  }
  return hi;
}

/* After an update: sleep until the predicted threshold crossing (there it fires without being stepped), forever, or
 * through the refractory period; stay awake when nothing is known. hint: see next_crossing (0: none). */
static GF_INLINE void settle(const gf_model *m, gf_data *d, const gf_pop *p, gf_kind kind, uint64_t *awake, int b,
                             int32_t g, double u, double iex, double iin, double gain, int32_t r, int64_t hint) {
  int64_t fire = 0;
  const int res = next_crossing(p, kind, u, iex, iin, gain, r, hint, &fire);
  const double scale = kind == GF_KIND_TDE_SPINN ? p->semd_scale : 1.0;
  if (res == GF_NEVER_FIRES ||
      (res == GF_UNKNOWN && (kind == GF_KIND_IAF ? may_sleep(p, u, iex > 0 ? iex : 0, 0)
                                                    : may_sleep(p, u, scale * gain * iex,
                                                                kind == GF_KIND_TDE_SPINN ? iin : 0)))) {
    sleep_until(m, d, p, awake, b, g, GF_FOREVER);
  } else if (res == GF_FIRES_AT && kind != GF_KIND_IAF && fire >= 1 && fire < GF_CALENDAR - 1) {
    plan_spike(d, p, awake, b, g, fire);
  } else if (res == GF_FIRES_AT) {
    if (fire >= 1) sleep_until(m, d, p, awake, b, g, d->step + 1 + (fire < GF_WHEEL - 2 ? fire : GF_WHEEL - 2));
    if (kind == GF_KIND_IAF && fire >= 1 && fire < GF_WHEEL - 2) d->cell[g].plan = GF_PLAN_FIRE;
  } else if (r == p->n_ref && p->refractory_sleep) {
    sleep_until(m, d, p, awake, b, g, d->step + p->n_ref + 1);
  }
}


/* Neuron g of population pi is about to take an input in its next-slot buffer: it gets its own state, awake at `at`;
 * an iaf sleeper that cannot fire keeps sleeping: its update absorbs the input (absorb). The population's fields
 * come as arguments (iaf: of kind GF_KIND_IAF; its first neuron and bitmap word): a projection's loop loads them once. */
static inline void reach_in(const gf_model *m, gf_data *d, int pi, int iaf, int32_t first, int word_off, int32_t g,
                            int64_t at) {
  const int j = g - first;
  const size_t wi = (size_t)(word_off + (j >> 6));
  const uint64_t bit = 1ULL << (j & 63);
  if (iaf && asleep_for_good(d, wi, bit, g))
    d->inbox[wi] |= bit;
  else
    materialise(m, d, pi, g, at);
}

/* reach_in for a buffer index (channel * n_neurons + neuron) of any population. */
static inline void reach(const gf_model *m, gf_data *d, int32_t slot, int64_t at) {
  const int32_t g = slot >= m->n_neurons ? slot - m->n_neurons : slot;
  const int pi = m->pop_of[g];
  const gf_pop *p = &m->pop[pi];
  reach_in(m, d, pi, p->kind == GF_KIND_IAF, p->offset, p->word_off, g, at);
}

static inline void deliver(const gf_model *m, gf_data *d, int32_t slot, double w, int64_t at) {
  reach(m, d, slot, at);
  d->buf[slot] += w;
}

static inline void record_spike(const gf_model *m, gf_data *d, int pi, int32_t g) {
  const gf_pop *p = &m->pop[pi];
  d->spikes[p->offset + d->n_spikes[pi]++] = g;
  d->counts[pi]++;
  if (d->rec) {
    if (d->rec_n < d->rec_cap) {
      gf_spike *s = &d->rec[d->rec_n++];
      s->t_us = (d->step + 1) * GF_STEP_US;
      s->population = pi;
      s->neuron = g - p->offset;
    } else {
      d->rec_lost++;
    }
  }
}

static inline int near(double a, double b, double tol) { return fabs(a - b) <= tol; }

/* ---- neuron updates (spec 1.3 and 2.1) -------------------------------------------------------- */

/* A GF_PLAN_FIRE sleeper at its predicted threshold crossing: the spike, and the state after this iteration in
 * closed form (reset, refractory, the currents decayed over the sleep and this iteration; no input reached it,
 * or it would have been woken), then its next plan. When it slept from the reset state, the trajectory now
 * starts there with smaller currents, so it cannot cross before the free iteration it crossed at this time. */
static GF_INLINE void fire_planned(const gf_model *m, gf_data *d, int pi, gf_kind kind, uint64_t *awake, int b,
                                   int32_t g) {
  gf_cell *c = &d->cell[g];
  const gf_pop *p = &m->pop[pi];
  const int64_t k = d->step - c->since; /* iterations slept before this one */
  const int64_t hint = c->u == p->u_reset && c->r == p->n_ref ? k - p->n_ref + 1 : 0;
  const double it0 = c->iex;
  if (kind == GF_KIND_IAF) d->firing[p->word_off + ((g - p->offset) >> 6)] &= ~(1ULL << b);
  c->u = p->u_reset;
  c->r = p->n_ref;
  const double iex = it0 * e_pow(p->e11ex, p->tau_ex, k + 1);
  c->iex = iex;
  c->iin *= e_pow(p->e11in, p->tau_in, k + 1);
  if (kind != GF_KIND_IAF) c->itp = it0 * e_pow(p->e11ex, p->tau_ex, k);
  record_spike(m, d, pi, g);
  if (kind == GF_KIND_TDE_NEST) { /* driven by m * I_T alone: the next spike of its train from the table */
    const double i_h = c->m * iex * p->e11ex_ref;
    const int64_t free_k = i_h > 0 ? reset_crossing(p, i_h, hint) : 0, fire = p->n_ref + free_k - 1;
    if (free_k && fire >= 1 && fire < GF_CALENDAR - 1 &&
        iex * e_pow(p->e11ex, p->tau_ex, fire) >= p->gain_reset) { /* the gain still holds then */
      calendar_spike(d, p, g, fire); /* asleep on, plan FIRE */
      return;
    }
  }
  c->plan = GF_PLAN_NONE;
  *awake |= 1ULL << b; /* settle puts it to sleep again (sleep_until expects an awake neuron) */
  settle(m, d, p, kind, awake, b, g, c->u, iex, c->iin, c->m, c->r, hint);
}

/* An iaf sleeper that cannot fire, with buffered input for this iteration: its update in closed form from the stored
 * state (it cannot cross threshold in it), then the input. Inhibition leaves it unable to fire (the future
 * trajectory only falls), so it sleeps on; after excitation it settles as after a stepped update. Inhibition alone
 * into a sleeper that is not refractory is not propagated: the stored state at `since` takes the input propagated
 * back there, P(k)^-1 (0, w), so that the free propagation gives the same state (exact in arithmetic) from the
 * iteration it reaches the neuron on; only over fold_span iterations. */
static GF_INLINE void absorb(const gf_model *m, gf_data *d, const gf_pop *p, uint64_t *awake, int b, int32_t g,
                             double bex, double bin) {
  gf_cell *c = &d->cell[g];
  const int n = m->n_neurons;
  const int64_t k = d->step + 1 - c->since;
  if (d->buf[g] + bex == 0 && c->r == 0 && k <= p->fold_span) {
    const double back = (d->buf[n + g] + bin) / p->e11in[k];
    d->buf[g] = 0;
    d->buf[n + g] = 0;
    c->iin += back;
    c->u -= p->q21in[k] * back / p->e22[k];
    return;
  }
  double u = c->u, iex = c->iex, iin = c->iin, gain = 0, itp = 0;
  int32_t r = c->r;
  propagate(p, GF_KIND_IAF, &u, &iex, &iin, &gain, &itp, &r, k);
  const double in_ex = d->buf[g] + bex;
  iex += in_ex;
  iin += d->buf[n + g] + bin;
  d->buf[g] = 0;
  d->buf[n + g] = 0;
  c->u = u;
  c->iex = iex;
  c->iin = iin;
  c->r = r;
  c->since = d->step + 1;
  if (in_ex != 0) {
    *awake |= 1ULL << b; /* as after its stepped update */
    c->quiet = 0;
    settle(m, d, p, GF_KIND_IAF, awake, b, g, u, iex, iin, 0, r, 0);
  }
}

/* One iaf_psc_exp step of the reference neuron; returns 1 if it crosses threshold. */
static int update_reference(const gf_pop *p, gf_data *d, int pi, double bex, double bin) {
  double u = d->ref_u[pi];
  int32_t r = d->ref_r[pi];
  if (r == 0)
    u = u * p->p22 + d->ref_iex[pi] * p->p21ex + d->ref_iin[pi] * p->p21in + p->i_e * p->p20;
  else
    --r;
  double iex = d->ref_iex[pi] * p->p11ex, iin = d->ref_iin[pi] * p->p11in;
  iex += 0.0 + bex;
  iin += 0.0 + bin;
  int fired = 0;
  if (u >= p->theta) {
    fired = 1;
    u = p->u_reset;
    r = p->n_ref;
  }
  d->ref_u[pi] = u;
  d->ref_r[pi] = r;
  d->ref_iex[pi] = iex;
  d->ref_iin[pi] = iin;
  return fired;
}

static inline int ref_at_rest(const gf_data *d, int pi) {
  return d->ref_u[pi] == 0 && d->ref_iex[pi] == 0 && d->ref_iin[pi] == 0 && d->ref_r[pi] == 0;
}

static void update_iaf(const gf_model *m, gf_data *d, int pi, double bex, double bin) {
  const gf_pop *p = &m->pop[pi];
  const int n = m->n_neurons;
  const double tol = m->quiet_tol;
  const double ru = d->ref_u[pi], rex = d->ref_iex[pi], rin = d->ref_iin[pi];
  const int32_t rr = d->ref_r[pi];
  const int can_sleep = !p->always_step;
  const int bcast_input = bex != 0 || bin != 0;
  /* in locals: the neuron updates store through pointers the compiler must assume may reach these fields */
  uint64_t *const active = d->active + p->word_off, *const awake_words = d->awake + p->word_off;
  uint64_t *const firing = d->firing + p->word_off, *const inbox = d->inbox + p->word_off;
  const int32_t first = p->offset, n_words = p->n_words;
  for (int wi = 0; wi < n_words; ++wi) {
    uint64_t *word = active + wi, *awake = awake_words + wi;
    const uint64_t planned = firing[wi];
    uint64_t bits = *awake | planned | inbox[wi];
    inbox[wi] = 0;
    while (bits) {
      const int b = ctz64(bits);
      bits &= bits - 1;
      const int32_t g = first + wi * 64 + b;
      gf_cell *c = &d->cell[g];
      if (!((*awake >> b) & 1)) {
        if ((planned >> b) & 1) fire_planned(m, d, pi, GF_KIND_IAF, awake, b, g);
        else absorb(m, d, p, awake, b, g, bex, bin);
        continue;
      }
      double u = c->u;
      int32_t r = c->r;
      const double i0 = d->i0[g];
      if (r == 0)
        u = u * p->p22 + c->iex * p->p21ex + c->iin * p->p21in + (p->i_e + i0) * p->p20;
      else
        --r;
      double iex = c->iex * p->p11ex, iin = c->iin * p->p11in;
      const double in_ex = d->buf[g], in_in = d->buf[n + g];
      const int had_input = (in_ex != 0) | (in_in != 0) | bcast_input;
      iex += in_ex + bex;
      iin += in_in + bin;
      d->buf[g] = 0;
      d->buf[n + g] = 0;
      if (u >= p->theta) {
        u = p->u_reset;
        r = p->n_ref;
        record_spike(m, d, pi, g);
      }
      if (!p->always_step && r == rr && i0 == 0 && near(u, ru, tol) && near(iex, rex, tol) && near(iin, rin, tol)) {
        *word &= ~(1ULL << b); /* back to the reference */
        *awake &= ~(1ULL << b);
        d->n_active[pi]--;
        continue;
      }
      c->u = u;
      c->r = r;
      c->iex = iex;
      c->iin = iin;
      c->quiet = had_input ? 0 : (uint8_t)(c->quiet < 255 ? c->quiet + 1 : 255);
      /* a neuron under frequent input is cheaper to step than to put to sleep and wake again */
      if (can_sleep && i0 == 0 && (c->quiet >= GF_QUIET_STEPS || r == p->n_ref))
        settle(m, d, p, GF_KIND_IAF, awake, b, g, u, iex, iin, 0, r, 0);
    }
  }
}

/* TDE neurons: excitatory channel = trigger current I_T, inhibitory channel = facilitation g (> 0).
 * NEST iaf_psc_exp_semd: gain m += g at each upward step of I_T, cleared when I_T < gain_reset, drive I_T*m.
 * SpiNNaker sEMD: m latched to g when I_T crosses gain_reset upwards (m = 0), drive g + scale*m*I_T. */
static GF_INLINE void update_tde_kind(const gf_model *m, gf_data *d, int pi, gf_kind kind) {
  const gf_pop *p = &m->pop[pi];
  const int n = m->n_neurons;
  const double tol = m->quiet_tol;
  const int spinn = kind == GF_KIND_TDE_SPINN;
  uint64_t *calendar = p->cal_off >= 0 ? cal_word(p, d, d->step, 0) : NULL;
  /* in locals: the neuron updates store through pointers the compiler must assume may reach these fields */
  uint64_t *const active = d->active + p->word_off, *const awake_words = d->awake + p->word_off;
  const int32_t first = p->offset, n_words = p->n_words;
  for (int wi = 0; wi < n_words; ++wi) {
    uint64_t *word = active + wi, *awake = awake_words + wi;
    uint64_t bits = *awake;
    if (calendar) {
      bits |= calendar[wi];
      calendar[wi] = 0; /* fired below; a spike planned below is later */
    }
    while (bits) {
      const int b = ctz64(bits);
      bits &= bits - 1;
      const int32_t g = first + wi * 64 + b;
      gf_cell *c = &d->cell[g];
      if (!((*awake >> b) & 1)) {
        fire_planned(m, d, pi, kind, awake, b, g);
        continue;
      }
      double u = c->u, it = c->iex, fac = c->iin, gain = c->m;
      int32_t r = c->r;
      if (!spinn) {
        if (it > c->itp)
          gain += fac;
        else if (it < p->gain_reset)
          gain = 0;
        if (r == 0)
          u = u * p->p22 + (it * gain) * p->p21ex;
        else
          --r;
      } else {
        if (gain == 0 && it >= p->gain_reset && c->itp < p->gain_reset)
          gain = fac;
        else if (it < p->gain_reset)
          gain = 0;
        if (r == 0)
          u = u * p->p22 + fac * p->p21in + (p->semd_scale * gain * it) * p->p21ex;
        else
          --r;
      }
      const double itp = it;
      const double in_it = d->buf[g], in_fac = d->buf[n + g];
      it = it * p->p11ex + in_it;
      fac = fac * p->p11in + in_fac;
      d->buf[g] = 0;
      d->buf[n + g] = 0;
      const int fired = u >= p->theta;
      if (fired) {
        u = p->u_reset;
        r = p->n_ref;
        record_spike(m, d, pi, g);
      }
      if (!p->always_step && r == 0 && gain == 0 && near(u, 0, tol) && near(it, 0, tol) && near(fac, 0, tol) && near(itp, 0, tol)) {
        *word &= ~(1ULL << b);
        *awake &= ~(1ULL << b);
        d->n_active[pi]--;
        c->u = c->iex = c->iin = c->m = c->itp = 0;
        continue;
      }
      c->u = u;
      c->r = r;
      c->iex = it;
      c->iin = fac;
      c->m = gain;
      c->itp = itp;
      /* asleep only when no gain step is due (the trigger current is not rising); a TDE's inputs are rare enough
       * that it tries to sleep right after one */
      if (!p->always_step && it <= itp)
        settle(m, d, p, kind, awake, b, g, u, it, fac, gain, r, 0);
    }
  }
}

static void update_tde(const gf_model *m, gf_data *d, int pi) {
  if (m->pop[pi].kind == GF_KIND_TDE_SPINN) update_tde_kind(m, d, pi, GF_KIND_TDE_SPINN);
  else update_tde_kind(m, d, pi, GF_KIND_TDE_NEST);
}

/* A broadcast input reaches every sleeper of an iaf population: those that cannot fire absorb it, the others
 * take it stepwise. */
static void broadcast_to_sleepers(const gf_model *m, gf_data *d, int pi) {
  const gf_pop *p = &m->pop[pi];
  for (int wi = 0; wi < p->n_words; ++wi) {
    uint64_t sleeping = d->active[p->word_off + wi] & ~d->awake[p->word_off + wi];
    while (sleeping) {
      const int b = ctz64(sleeping);
      sleeping &= sleeping - 1;
      const int32_t g = p->offset + wi * 64 + b;
      if (d->cell[g].wake_at == GF_FOREVER) d->inbox[p->word_off + wi] |= 1ULL << b;
      else wake(m, d, pi, g, d->step);
    }
  }
}

/* Any neuron of the population to update this step: awake, or an iaf one firing at a planned crossing or holding
 * input, or a TDE one with a spike in the calendar. */
static inline int has_work(const gf_pop *p, gf_data *d) {
  uint64_t any = 0;
  if (p->kind == GF_KIND_IAF)
    for (int wi = p->word_off; wi < p->word_off + p->n_words; ++wi) any |= d->awake[wi] | d->firing[wi] | d->inbox[wi];
  else {
    const uint64_t *calendar = p->cal_off >= 0 ? cal_word(p, d, d->step, 0) : NULL;
    for (int wi = 0; wi < p->n_words; ++wi) any |= d->awake[p->word_off + wi] | (calendar ? calendar[wi] : 0);
  }
  return any != 0;
}

static void update_population(const gf_model *m, gf_data *d, int pi) {
  const gf_pop *p = &m->pop[pi];
  d->n_spikes[pi] = 0;
  const double bex = d->bcast[pi][GF_CH_EX], bin = d->bcast[pi][GF_CH_IN];
  d->bcast[pi][GF_CH_EX] = d->bcast[pi][GF_CH_IN] = 0;
  if (p->kind != GF_KIND_IAF) {
    if (d->n_active[pi] && has_work(p, d)) update_tde(m, d, pi);
    return;
  }
  if (bex != 0 || bin != 0) broadcast_to_sleepers(m, d, pi);
  const int ref_moves = !ref_at_rest(d, pi) || bex != 0 || bin != 0 || p->i_e != 0;
  if (ref_moves) {
    /* If the reference fires, every follower fires: make them individuals first (old state) so that the
     * pass below updates, resets and records them in index order. */
    double su = d->ref_u[pi], sex = d->ref_iex[pi], sin = d->ref_iin[pi];
    const int32_t sr = d->ref_r[pi];
    if (update_reference(p, d, pi, bex, bin)) {
      double nu = d->ref_u[pi], nex = d->ref_iex[pi], nin = d->ref_iin[pi];
      const int32_t nr = d->ref_r[pi];
      d->ref_u[pi] = su;
      d->ref_iex[pi] = sex;
      d->ref_iin[pi] = sin;
      d->ref_r[pi] = sr;
      for (int j = 0; j < p->size; ++j) materialise(m, d, pi, p->offset + j, d->step);
      d->ref_u[pi] = nu;
      d->ref_iex[pi] = nex;
      d->ref_iin[pi] = nin;
      d->ref_r[pi] = nr;
    }
    const double tol = m->quiet_tol;
    if (d->ref_r[pi] == 0 && fabs(d->ref_u[pi]) <= tol && fabs(d->ref_iex[pi]) <= tol &&
        fabs(d->ref_iin[pi]) <= tol)
      d->ref_u[pi] = d->ref_iex[pi] = d->ref_iin[pi] = 0;
  }
  if (d->n_active[pi] && has_work(p, d)) update_iaf(m, d, pi, bex, bin);
}

/* ---- spike routing (spec 1.4, 3.4) ------------------------------------------------------------ */

static void route_list(const gf_model *m, gf_data *d, const gf_proj *q, const int32_t *src_global,
                       const uint16_t *src_local, int count) {
  if (count == 0) return;
  if (q->broadcast) {
    d->bcast[q->tgt][q->ch] += q->weight * (double)count;
    return;
  }
  /* every target is in population q->tgt: its fields, the arrays and the step in locals, loaded once (the stores
   * below would make the compiler reload them per synapse) */
  const int off = m->pop[q->src].offset, n = m->n_neurons, pi = q->tgt;
  const gf_pop *tp = &m->pop[pi];
  const int iaf = tp->kind == GF_KIND_IAF, word_off = tp->word_off;
  const int32_t first = tp->offset;
  const int64_t at = d->step + 1;
  double *buf = d->buf;
  if (q->convergent) { /* each target's sum takes the same additions as spike by spike */
    int32_t n_hit = 0, *hits = d->hits, *hit_list = d->hit_list;
    const int32_t *slots = m->syn_tgt + m->row_start[q->row_off]; /* rows of one synapse each: slot of source i */
    for (int k = 0; k < count; ++k) {
      const int32_t slot = slots[src_global ? src_global[k] - off : src_local[k]];
      hit_list[n_hit] = slot; /* kept only at a target's first hit (no branch: the hits come in no order) */
      n_hit += hits[slot]++ == 0;
    }
    const double w = q->weight;
    for (int32_t h = 0; h < n_hit; ++h) {
      const int32_t slot = hit_list[h];
      reach_in(m, d, pi, iaf, first, word_off, slot >= n ? slot - n : slot, at);
      for (int32_t c = hits[slot]; c > 0; --c) buf[slot] += w;
      hits[slot] = 0;
    }
    return;
  }
  const int32_t *rows = m->row_start + q->row_off, *syn_tgt = m->syn_tgt;
  const double *syn_w = m->syn_w;
  for (int k = 0; k < count; ++k) {
    const int i = src_global ? src_global[k] - off : src_local[k];
    for (int32_t s = rows[i], end = rows[i + 1]; s < end; ++s) {
      const int32_t slot = syn_tgt[s];
      reach_in(m, d, pi, iaf, first, word_off, slot >= n ? slot - n : slot, at);
      buf[slot] += syn_w[s];
    }
  }
}

static int64_t poisson_gap(const gf_poisson *ps, gf_rng *rng) {
  if (ps->lambda <= 0) return INT64_MAX / 4;
  const double g = floor(log(gf_rng_uniform_pos(rng)) / ps->log_p_zero);
  return g > 1e15 ? (int64_t)1e15 : (int64_t)g;
}

/* Number of spikes in a step known to have at least one (zero-truncated Poisson, inverse CDF). */
static int32_t poisson_count(const gf_poisson *ps, gf_rng *rng) {
  const double target = gf_rng_uniform_pos(rng) * ps->p_some;
  double term = ps->lambda * ps->p_zero, cum = term;
  int32_t k = 1;
  while (cum < target && k < 1000) {
    ++k;
    term *= ps->lambda / k;
    cum += term;
  }
  return k;
}

/* Put source i of group ps in the calendar row of its next spike, or of the step GF_CALENDAR - 1 after `now` when the
 * spike is further ahead (it is looked at again there). */
static inline void poisson_plan(const gf_poisson *ps, gf_data *d, int i, int64_t now) {
  const int64_t next = d->pois_next[ps->rng_off + i], at = next - now < GF_CALENDAR ? next : now + GF_CALENDAR - 1;
  d->pois_cal[ps->cal_off + (size_t)((uint64_t)at % GF_CALENDAR) * (size_t)ps->n_words + (size_t)(i >> 6)] |=
      1ULL << (i & 63);
}

void gf_poisson_plan(const gf_model *m, gf_data *d) {
  memset(d->pois_cal, 0, (size_t)m->total_pois_words * sizeof *d->pois_cal);
  for (int s = 0; s < m->n_poisson; ++s)
    for (int i = 0; i < m->poisson[s].n; ++i) poisson_plan(&m->poisson[s], d, i, d->step);
}

void gf_poisson_start(const gf_model *m, gf_data *d) {
  for (int s = 0; s < m->n_poisson; ++s) {
    const gf_poisson *ps = &m->poisson[s];
    for (int i = 0; i < ps->n; ++i) {
      gf_rng *rng = &d->rng[ps->rng_off + i];
      d->pois_next[ps->rng_off + i] = poisson_gap(ps, rng);
      d->pois_count[ps->rng_off + i] = poisson_count(ps, rng);
    }
  }
  gf_poisson_plan(m, d);
}

static void route(const gf_model *m, gf_data *d) {
  const int64_t n = d->step;
  for (int pi = 0; pi < m->n_pops; ++pi) {
    const gf_pop *p = &m->pop[pi];
    if (d->n_spikes[pi] == 0 && p->history == 0) continue;
    const int32_t *now = d->spikes + p->offset;
    for (int k = 0; k < m->n_out[pi]; ++k) {
      const gf_proj *q = &m->proj[m->out[pi][k]];
      if (q->delay == 1) {
        route_list(m, d, q, now, NULL, d->n_spikes[pi]);
      } else {
        const int64_t from = n - (q->delay - 1); /* spikes of that step reach slot n + 1 now */
        if (from < 0) continue;
        const int slot = (int)(from % p->history);
        route_list(m, d, q, NULL, d->hist_idx + p->hist_off + (size_t)slot * p->size, d->hist_n[d->hist_n_off[pi] + slot]);
      }
    }
    if (p->history) {
      const int slot = (int)(n % p->history);
      uint16_t *h = d->hist_idx + p->hist_off + (size_t)slot * p->size;
      for (int k = 0; k < d->n_spikes[pi]; ++k) h[k] = (uint16_t)(now[k] - p->offset);
      d->hist_n[d->hist_n_off[pi] + slot] = d->n_spikes[pi];
    }
  }
  for (int s = 0; s < m->n_poisson; ++s) {
    const gf_poisson *ps = &m->poisson[s];
    uint64_t *row = d->pois_cal + ps->cal_off + (size_t)((uint64_t)n % GF_CALENDAR) * (size_t)ps->n_words;
    for (int wi = 0; wi < ps->n_words; ++wi) {
      uint64_t bits = row[wi];
      row[wi] = 0;
      while (bits) {
        const int i = wi * 64 + ctz64(bits);
        bits &= bits - 1;
        const int idx = ps->rng_off + i;
        if (d->pois_next[idx] == n) {
          deliver(m, d, ps->tgt_first + i, ps->weight * (double)d->pois_count[idx], n + 1);
          gf_rng *rng = &d->rng[idx];
          d->pois_next[idx] = n + 1 + poisson_gap(ps, rng);
          d->pois_count[idx] = poisson_count(ps, rng);
        }
        poisson_plan(ps, d, i, n);
      }
    }
  }
}

/* ---- read-out observers (spec 4) -------------------------------------------------------------- */

static void observe(const gf_model *m, gf_data *d) {
  const int64_t stamp = d->step + 1;
  if (m->pop_mot1 >= 0 && d->n_spikes[m->pop_mot1]) d->last_mot1 = stamp;
  if (m->pop_mot2 >= 0 && d->n_spikes[m->pop_mot2]) d->last_mot2 = stamp;
  if (m->pop_ofi >= 0) {
    const double k = (double)d->n_spikes[m->pop_ofi];
    d->rate_slow = d->rate_slow * m->rate_decay_slow + k;
    d->rate_fast = d->rate_fast * m->rate_decay_fast + k;
  }
  const int w = m->pop_wta;
  if (d->n_spikes[w]) {
    d->winner = d->spikes[m->pop[w].offset + d->n_spikes[w] - 1] - m->pop[w].offset;
    if (m->cfg.network == GF_NETWORK_SPINNAKER && stamp >= d->spinn_turn_end) {
      const double angle = m->spinn_turn_angle[d->winner], rate = m->par[P_ANGULAR_SPEED];
      if (rate > 0 && angle != 0) {
        d->spinn_turn_end = stamp + (int64_t)llround(fabs(angle) / rate / (GF_STEP_US * 1e-6));
        d->spinn_yaw = angle > 0 ? rate : -rate;
      }
    }
  }
}

/* ---- input ------------------------------------------------------------------------------------ */

/* Mode N: a new DC window starts; the latest frame of the last window (at most dc_event_cap of its events,
 * drawn without replacement) sets the DC of every SPTC for the whole window (spec 6.3). */
static void dc_window_start(const gf_model *m, gf_data *d, uint8_t *next_mask) {
  memset(next_mask, 0, (size_t)m->n_neurons);
  size_t keep = d->frame_n;
  if (keep > (size_t)m->dc_cap) {
    gf_rng *rng = &d->rng[m->n_rng - 1];
    for (size_t i = 0; i < (size_t)m->dc_cap; ++i) {
      const size_t j = i + (size_t)gf_rng_below(rng, d->frame_n - i);
      const int32_t t = d->frame_target[i];
      d->frame_target[i] = d->frame_target[j];
      d->frame_target[j] = t;
    }
    keep = (size_t)m->dc_cap;
  }
  for (size_t i = 0; i < keep; ++i) next_mask[d->frame_target[i]] = 1;
  d->frame_n = 0;
  d->frame_t_us = -1;
}

static void inject_inputs(const gf_model *m, gf_data *d) {
  const int64_t n = d->step;
  const int dc = m->cfg.input_mode == GF_INPUT_DC;
  const double w = m->par[P_W_DVS_SPTC];
  while (d->head < d->n_pending && d->pending[d->head].step == n) {
    const gf_pending *e = &d->pending[d->head++];
    if (e->kind == GF_PENDING_SPIKE) {
      deliver(m, d, e->target, e->weight, n);
    } else if (!dc) {
      deliver(m, d, e->target, w, n);
    } else if (e->t_us >= d->frame_t_us) {
      if (e->t_us > d->frame_t_us) d->frame_n = 0;
      d->frame_t_us = e->t_us;
      d->frame_target[d->frame_n++] = e->target;
    }
  }
}

static void apply_dc(const gf_model *m, gf_data *d, const uint8_t *mask) {
  for (int pi = 0; pi < m->n_pops; ++pi) {
    if (m->pop[pi].role != GF_ROLE_SPTC) continue;
    for (int j = 0; j < m->pop[pi].size; ++j) {
      const int32_t g = m->pop[pi].offset + j;
      const double v = mask[g] ? m->dc_amplitude : 0.0;
      if (d->i0[g] == v) continue;
      materialise(m, d, pi, g, d->step + 1);
      d->i0[g] = v;
    }
  }
}

static int pending_before(const gf_pending *a, const gf_pending *b) {
  return a->step < b->step || (a->step == b->step && a->order - b->order > UINT32_MAX / 2); /* a pushed first */
}

/* Stable merge sort of the unread part of the queue by delivery step (camera events usually arrive in order:
 * then nothing moves). */
static void sort_pending(gf_data *d) {
  gf_pending *a = d->pending + d->head, *tmp = d->scratch;
  const size_t n = d->n_pending - d->head;
  size_t ordered = 1;
  while (ordered < n && !pending_before(&a[ordered], &a[ordered - 1])) ++ordered;
  if (ordered >= n) {
    d->pending_sorted = 1;
    return;
  }
  for (size_t width = 1; width < n; width *= 2) {
    for (size_t lo = 0; lo < n; lo += 2 * width) {
      const size_t mid = lo + width < n ? lo + width : n, hi = lo + 2 * width < n ? lo + 2 * width : n;
      size_t i = lo, j = mid, k = lo;
      while (i < mid && j < hi) tmp[k++] = pending_before(&a[j], &a[i]) ? a[j++] : a[i++];
      while (i < mid) tmp[k++] = a[i++];
      while (j < hi) tmp[k++] = a[j++];
    }
    memcpy(a, tmp, n * sizeof *a);
  }
  d->pending_sorted = 1;
}

int64_t gf_pending_step(const gf_model *m, const gf_pending *p) {
  const int64_t stamp = (p->t_us + GF_STEP_US - 1) / GF_STEP_US; /* t_us >= 0 */
  if (p->kind == GF_PENDING_CAMERA && m->cfg.input_mode == GF_INPUT_EVENTS) return stamp + m->dvs_delay - 1;
  return stamp;
}

/* Make room for n more queued inputs (drops what has been read); 0 with a message when full. */
static int reserve(const gf_model *model, gf_data *data, size_t n, char *msg, size_t msg_len) {
  if (data->head > 0) {
    memmove(data->pending, data->pending + data->head, (data->n_pending - data->head) * sizeof *data->pending);
    data->n_pending -= data->head;
    data->head = 0;
  }
  if (n > model->event_capacity - data->n_pending) {
    if (msg && msg_len > 0)
      snprintf(msg, msg_len, "events: %zu pending + %zu new exceed event_capacity %zu", data->n_pending, n,
               model->event_capacity);
    return 0;
  }
  return 1;
}

gf_status gf_push_events(const gf_model *model, gf_data *data, const gf_event *events, size_t n, char *msg,
                         size_t msg_len) {
  if (!model || !data || (!events && n > 0)) return GF_ERR_ARG;
  const int64_t now_us = data->step * GF_STEP_US;
  for (size_t i = 0; i < n; ++i) {
    const gf_event *e = &events[i];
    if (e->t_us < now_us || e->t_us > INT64_MAX / 4) {
      if (msg && msg_len > 0)
        snprintf(msg, msg_len, "event %zu: t_us must be >= the current time %lld us (got %lld)", i,
                 (long long)now_us, (long long)e->t_us);
      return GF_ERR_EVENT;
    }
    const char *field = NULL;
    int32_t value = 0, highest = 1;
    if (e->x < 0 || e->x >= model->cam_width) field = "x", value = e->x, highest = model->cam_width - 1;
    else if (e->y < 0 || e->y >= model->cam_height) field = "y", value = e->y, highest = model->cam_height - 1;
    else if (e->polarity != 0 && e->polarity != 1) field = "polarity", value = e->polarity;
    if (field) {
      if (msg && msg_len > 0)
        snprintf(msg, msg_len, "event %zu: %s must be in [0, %d] (got %d)", i, field, (int)highest, (int)value);
      return GF_ERR_EVENT;
    }
  }
  if (!reserve(model, data, n, msg, msg_len)) return GF_ERR_EVENT;
  /* the queue's end, the push counter and the pixel table in locals: the entries' stores would reload them */
  gf_pending *queue = data->pending + data->n_pending;
  const int32_t *pixel_target = model->pixel_target, width = model->cam_width;
  const uint32_t order = data->push_order;
  for (size_t i = 0; i < n; ++i) {
    const gf_event *e = &events[i];
    gf_pending *p = &queue[i];
    p->t_us = e->t_us;
    p->weight = 0;
    p->target = pixel_target[2 * (e->y * width + e->x) + e->polarity];
    p->order = order + (uint32_t)i;
    p->kind = GF_PENDING_CAMERA;
    p->step = gf_pending_step(model, p);
  }
  data->n_pending += n;
  data->push_order = order + (uint32_t)n;
  if (n) data->pending_sorted = 0;
  return GF_OK;
}

/* ---- the step loop ---------------------------------------------------------------------------- */

gf_status gf_advance(const gf_model *model, gf_data *data, int64_t t_us) {
  if (!model || !data) return GF_ERR_ARG;
  const int64_t target = t_us >= 0 ? t_us / GF_STEP_US : -1;
  if (target < data->step) return GF_ERR_TIME;
  const gf_model *m = model;
  gf_data *d = data;
  if (!d->pending_sorted) sort_pending(d);
  memset(d->counts, 0, sizeof d->counts);
  d->winner = -1;
  const int dc = m->cfg.input_mode == GF_INPUT_DC;
  while (d->step < target) {
    int new_window = 0;
    if (dc && d->step % m->dc_window == 0) {
      dc_window_start(m, d, d->dc_next);
      new_window = 1;
    }
    wake_scheduled(m, d);
    inject_inputs(m, d);
    for (int pi = 0; pi < m->n_pops; ++pi) update_population(m, d, pi);
    route(m, d);
    observe(m, d);
    if (new_window) apply_dc(m, d, d->dc_next);
    d->step++;
  }
  return GF_OK;
}

int64_t gf_time_us(const gf_data *data) { return data ? data->step * GF_STEP_US : 0; }

void gf_get_outputs(const gf_model *model, const gf_data *data, gf_outputs *out) {
  if (!model || !data || !out) return;
  const double *v = model->par;
  out->winner = data->winner;
  out->ofi_rate_hz = model->rate_norm * (data->rate_slow - data->rate_fast);
  if (model->cfg.network == GF_NETWORK_SPINNAKER) {
    const int turning = data->step < data->spinn_turn_end;
    out->forward_velocity = v[P_SPINN_VELOCITY];
    out->yaw_rate = turning ? data->spinn_yaw : 0;
    out->turning = !turning ? GF_TURN_NONE : data->spinn_yaw > 0 ? GF_TURN_LEFT : GF_TURN_RIGHT;
    return;
  }
  const int left = data->step - data->last_mot1 < model->turn_hold_steps;
  const int right = data->step - data->last_mot2 < model->turn_hold_steps;
  if (left || right) {
    out->forward_velocity = v[P_TURN_VELOCITY];
    out->yaw_rate = left ? v[P_ANGULAR_SPEED] : -v[P_ANGULAR_SPEED];
    out->turning = left ? GF_TURN_LEFT : GF_TURN_RIGHT;
  } else {
    double vel = v[P_MAX_VELOCITY] * (1 - v[P_VELOCITY_GAIN] * out->ofi_rate_hz);
    out->forward_velocity = vel < 0 ? 0 : vel > v[P_MAX_VELOCITY] ? v[P_MAX_VELOCITY] : vel;
    out->yaw_rate = 0;
    out->turning = GF_TURN_NONE;
  }
}

void gf_spike_counts(const gf_model *model, const gf_data *data, uint32_t *counts) {
  if (!model || !data || !counts) return;
  for (int p = 0; p < model->n_pops; ++p) counts[p] = data->counts[p];
}

void gf_record_spikes(gf_data *data, gf_spike *buffer, size_t capacity) {
  if (!data) return;
  data->rec = capacity ? buffer : NULL;
  data->rec_cap = buffer ? capacity : 0;
  data->rec_n = data->rec_lost = 0;
}

size_t gf_recorded_spikes(const gf_data *data, size_t *lost) {
  if (!data) return 0;
  if (lost) *lost = data->rec_lost;
  return data->rec_n;
}

void gf_clear_spike_record(gf_data *data) {
  if (data) data->rec_n = data->rec_lost = 0;
}

/* ---- probing ---------------------------------------------------------------------------------- */

static int valid_neuron(const gf_model *m, int population, int neuron) {
  return population >= 0 && population < m->n_pops && neuron >= 0 && neuron < m->pop[population].size;
}

gf_status gf_inject_spike(const gf_model *model, gf_data *data, int population, int neuron, int channel,
                          double weight, int64_t t_us, char *msg, size_t msg_len) {
  if (!model || !data) return GF_ERR_ARG;
  const int64_t now_us = data->step * GF_STEP_US;
  if (!valid_neuron(model, population, neuron)) {
    if (msg && msg_len > 0) snprintf(msg, msg_len, "population %d / neuron %d does not exist", population, neuron);
    return GF_ERR_ARG;
  }
  const int tde = model->pop[population].kind != GF_KIND_IAF;
  const int ok_channel = tde ? (channel == GF_CH_EX || channel == GF_CH_IN) && weight >= 0
                             : channel == (weight > 0 ? GF_CH_EX : GF_CH_IN);
  if (!ok_channel || !isfinite(weight)) {
    if (msg && msg_len > 0) snprintf(msg, msg_len, "channel %d does not fit weight %g pA", channel, weight);
    return GF_ERR_ARG;
  }
  if (t_us < now_us || t_us > INT64_MAX / 4) {
    if (msg && msg_len > 0)
      snprintf(msg, msg_len, "t_us must be >= the current time %lld us (got %lld)", (long long)now_us, (long long)t_us);
    return GF_ERR_EVENT;
  }
  if (!reserve(model, data, 1, msg, msg_len)) return GF_ERR_EVENT;
  gf_pending *p = &data->pending[data->n_pending++];
  p->t_us = t_us;
  p->weight = weight;
  p->target = channel * model->n_neurons + model->pop[population].offset + neuron;
  p->order = data->push_order++;
  p->kind = GF_PENDING_SPIKE;
  p->step = gf_pending_step(model, p);
  data->pending_sorted = 0;
  return GF_OK;
}

gf_status gf_set_current(const gf_model *model, gf_data *data, int population, int neuron, double current) {
  if (!model || !data || !valid_neuron(model, population, neuron) || !isfinite(current)) return GF_ERR_ARG;
  if (model->pop[population].kind != GF_KIND_IAF) return GF_ERR_ARG;
  const int32_t g = model->pop[population].offset + neuron;
  materialise(model, data, population, g, data->step);
  data->i0[g] = current;
  return GF_OK;
}

gf_status gf_neuron(const gf_model *model, const gf_data *data, int population, int neuron,
                    gf_neuron_state *state) {
  if (!model || !data || !state || !valid_neuron(model, population, neuron)) return GF_ERR_ARG;
  const gf_pop *p = &model->pop[population];
  const int j = neuron, g = p->offset + neuron;
  const int own = (data->active[p->word_off + (j >> 6)] >> (j & 63)) & 1;
  const int awake = (data->awake[p->word_off + (j >> 6)] >> (j & 63)) & 1;
  double u = own ? data->cell[g].u : data->ref_u[population];
  double iex = own ? data->cell[g].iex : data->ref_iex[population];
  double iin = own ? data->cell[g].iin : data->ref_iin[population];
  double gain = own ? data->cell[g].m : 0, itp = own ? data->cell[g].itp : 0;
  int32_t r = own ? data->cell[g].r : data->ref_r[population];
  if (own && !awake) gf_sleeper_state(p, data, g, data->step, &u, &iex, &iin, &gain, &itp, &r);
  state->v_m = p->e_l + u;
  state->i_ex = iex;
  state->i_in = iin;
  state->gain = gain;
  state->refractory_steps = r;
  return GF_OK;
}
