/* The mutable data: creation, reset, and the versioned little-endian state image. */
#include "gf_internal.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

gf_status gf_data_create(const gf_model *model, gf_data **data) {
  if (!model || !data) return GF_ERR_ARG;
  *data = NULL;
  gf_data *d = calloc(1, sizeof *d);
  if (!d) return GF_ERR_NOMEM;
  const size_t n = (size_t)model->n_neurons, cap = model->event_capacity;
  int slots = 0;
  for (int p = 0; p < model->n_pops; ++p) {
    d->hist_n_off[p] = slots;
    slots += model->pop[p].history;
  }
  d->hist_slots = slots;
  d->u = calloc(n, sizeof *d->u);
  d->iex = calloc(n, sizeof *d->iex);
  d->iin = calloc(n, sizeof *d->iin);
  d->m = calloc(n, sizeof *d->m);
  d->itp = calloc(n, sizeof *d->itp);
  d->i0 = calloc(n, sizeof *d->i0);
  d->r = calloc(n, sizeof *d->r);
  d->buf = calloc(2 * n, sizeof *d->buf);
  d->active = calloc((size_t)model->total_words, sizeof *d->active);
  d->awake = calloc((size_t)model->total_words, sizeof *d->awake);
  d->since = calloc(n, sizeof *d->since);
  d->quiet = calloc(n, 1);
  d->wake_at = calloc(n, sizeof *d->wake_at);
  d->wheel = calloc((size_t)GF_WHEEL * (size_t)model->total_words, sizeof *d->wheel);
  d->plan = calloc(n, 1);
  d->firing = calloc((size_t)model->total_words, sizeof *d->firing);
  d->inbox = calloc((size_t)model->total_words, sizeof *d->inbox);
  d->burst = calloc((size_t)model->total_burst_words + 1, sizeof *d->burst);
  d->spikes = calloc(n, sizeof *d->spikes);
  d->hist_idx = calloc((size_t)model->total_hist + 1, sizeof *d->hist_idx);
  d->hist_n = calloc((size_t)slots + 1, sizeof *d->hist_n);
  d->rng = calloc((size_t)model->n_rng, sizeof *d->rng);
  d->pois_next = calloc((size_t)model->n_rng, sizeof *d->pois_next);
  d->pois_count = calloc((size_t)model->n_rng, sizeof *d->pois_count);
  d->pending = calloc(cap, sizeof *d->pending);
  d->scratch = calloc(cap, sizeof *d->scratch);
  d->frame_target = calloc(cap, sizeof *d->frame_target);
  d->dc_next = calloc(n, 1);
  if (!d->u || !d->iex || !d->iin || !d->m || !d->itp || !d->i0 || !d->r || !d->buf || !d->active || !d->awake || !d->since || !d->quiet || !d->wake_at || !d->wheel || !d->plan || !d->firing || !d->inbox || !d->burst || !d->spikes ||
      !d->hist_idx || !d->hist_n || !d->rng || !d->pois_next || !d->pois_count || !d->pending || !d->scratch ||
      !d->frame_target || !d->dc_next) {
    gf_data_free(d);
    return GF_ERR_NOMEM;
  }
  gf_reset(model, d);
  *data = d;
  return GF_OK;
}

void gf_data_free(gf_data *d) {
  if (!d) return;
  free(d->u);
  free(d->iex);
  free(d->iin);
  free(d->m);
  free(d->itp);
  free(d->i0);
  free(d->r);
  free(d->buf);
  free(d->active);
  free(d->awake);
  free(d->since);
  free(d->quiet);
  free(d->wake_at);
  free(d->wheel);
  free(d->plan);
  free(d->firing);
  free(d->inbox);
  free(d->burst);
  free(d->spikes);
  free(d->hist_idx);
  free(d->hist_n);
  free(d->rng);
  free(d->pois_next);
  free(d->pois_count);
  free(d->pending);
  free(d->scratch);
  free(d->frame_target);
  free(d->dc_next);
  free(d);
}

void gf_reset(const gf_model *model, gf_data *d) {
  if (!model || !d) return;
  const size_t n = (size_t)model->n_neurons;
  d->step = 0;
  memset(d->u, 0, n * sizeof *d->u);
  memset(d->iex, 0, n * sizeof *d->iex);
  memset(d->iin, 0, n * sizeof *d->iin);
  memset(d->m, 0, n * sizeof *d->m);
  memset(d->itp, 0, n * sizeof *d->itp);
  memset(d->i0, 0, n * sizeof *d->i0);
  memset(d->r, 0, n * sizeof *d->r);
  memset(d->buf, 0, 2 * n * sizeof *d->buf);
  memset(d->active, 0, (size_t)model->total_words * sizeof *d->active);
  memset(d->awake, 0, (size_t)model->total_words * sizeof *d->awake);
  memset(d->since, 0, n * sizeof *d->since);
  memset(d->quiet, 0, n);
  for (size_t i = 0; i < n; ++i) d->wake_at[i] = GF_FOREVER;
  memset(d->wheel, 0, (size_t)GF_WHEEL * (size_t)model->total_words * sizeof *d->wheel);
  memset(d->wheel_n, 0, sizeof d->wheel_n);
  memset(d->plan, 0, n);
  memset(d->firing, 0, (size_t)model->total_words * sizeof *d->firing);
  memset(d->inbox, 0, (size_t)model->total_words * sizeof *d->inbox);
  memset(d->burst, 0, (size_t)model->total_burst_words * sizeof *d->burst);
  memset(d->hist_n, 0, sizeof *d->hist_n * (size_t)(d->hist_slots + 1));
  /* every neuron starts as a follower of its population's reference, which holds V_m(0) (spec 1.5) */
  for (int p = 0; p < model->n_pops; ++p) {
    d->ref_u[p] = model->pop[p].u_init;
    d->ref_iex[p] = d->ref_iin[p] = 0;
    d->ref_r[p] = 0;
    d->bcast[p][0] = d->bcast[p][1] = 0;
    d->n_active[p] = 0;
    d->n_spikes[p] = 0;
    d->counts[p] = 0;
    if (model->pop[p].kind != GF_KIND_IAF && model->pop[p].u_init != 0) {
      /* TDE references stay at rest: start a TDE away from rest as individuals */
      d->ref_u[p] = 0;
      for (int j = 0; j < model->pop[p].size; ++j) {
        const int g = model->pop[p].offset + j;
        d->active[model->pop[p].word_off + j / 64] |= 1ULL << (j % 64);
        d->awake[model->pop[p].word_off + j / 64] |= 1ULL << (j % 64);
        d->u[g] = model->pop[p].u_init;
      }
      d->n_active[p] = model->pop[p].size;
    }
  }
  for (int p = 0; p < model->n_pops; ++p)
    if (model->pop[p].always_step)
      for (int j = 0; j < model->pop[p].size; ++j) gf_materialise(model, d, p, model->pop[p].offset + j, 0);
  for (int i = 0; i < model->n_rng; ++i) gf_rng_seed(&d->rng[i], model->cfg.seed, (uint64_t)i);
  gf_poisson_start(model, d);
  d->n_pending = d->head = 0;
  d->pending_sorted = 1;
  d->push_order = 0;
  d->frame_t_us = -1;
  d->frame_n = 0;
  d->last_mot1 = d->last_mot2 = GF_NEVER;
  d->rate_slow = d->rate_fast = 0;
  d->winner = -1;
  d->spinn_turn_end = 0;
  d->spinn_yaw = 0;
  d->rec_n = d->rec_lost = 0;
}

/* ---- state image ------------------------------------------------------------------------------
 * One routine walks the state for saving and for loading. Loading runs it twice: a dry pass that only
 * checks the image (no change to data on error), then the pass that writes. */

enum { GF_STATE_VERSION = 2 };
static const uint8_t magic[4] = {'G', 'F', 'S', 'N'};

typedef struct io {
  uint8_t *out;
  const uint8_t *in;
  size_t pos, size;
  int load, apply, bad;
} io;

static uint64_t xfer(io *s, uint64_t v, int bytes) {
  if (s->pos + (size_t)bytes > s->size) {
    s->bad = 1;
    return 0;
  }
  if (!s->load) {
    for (int b = 0; b < bytes; ++b) s->out[s->pos + (size_t)b] = (uint8_t)(v >> (8 * b));
  } else {
    v = 0;
    for (int b = 0; b < bytes; ++b) v |= (uint64_t)s->in[s->pos + (size_t)b] << (8 * b);
  }
  s->pos += (size_t)bytes;
  return v;
}

static void xf64(io *s, double *p) {
  uint64_t bits;
  memcpy(&bits, p, sizeof bits);
  bits = xfer(s, bits, 8);
  if (s->apply) memcpy(p, &bits, sizeof bits);
}

static int64_t xi64(io *s, int64_t *p, int64_t lo, int64_t hi) {
  const int64_t v = (int64_t)xfer(s, (uint64_t)*p, 8);
  if (s->load && (v < lo || v > hi)) s->bad = 1;
  if (s->apply) *p = v;
  return v;
}

static int32_t xi32(io *s, int32_t *p, int32_t lo, int32_t hi) {
  const int32_t v = (int32_t)(uint32_t)xfer(s, (uint32_t)*p, 4);
  if (s->load && (v < lo || v > hi)) s->bad = 1;
  if (s->apply) *p = v;
  return v;
}

static uint64_t fingerprint(const gf_model *m) {
  uint64_t h = 1469598103934665603ULL; /* FNV-1a over the configuration */
  const uint8_t *b = (const uint8_t *)m->par;
  for (size_t i = 0; i < sizeof m->par; ++i) h = (h ^ b[i]) * 1099511628211ULL;
  const uint64_t extra[4] = {(uint64_t)m->cfg.network, (uint64_t)m->cfg.profile, (uint64_t)m->cfg.input_mode,
                             (uint64_t)m->n_neurons};
  for (int i = 0; i < 4; ++i) h = (h ^ extra[i]) * 1099511628211ULL;
  return h;
}

static void walk(const gf_model *m, gf_data *d, io *s) {
  for (int i = 0; i < 4; ++i)
    if ((uint8_t)xfer(s, magic[i], 1) != magic[i]) s->bad = 1;
  if (xfer(s, GF_STATE_VERSION, 4) != GF_STATE_VERSION) s->bad = 1;
  if (xfer(s, fingerprint(m), 8) != fingerprint(m)) s->bad = 1;
  if (s->bad) return;
  const int64_t big = INT64_MAX / 4;
  const int64_t step = xi64(s, &d->step, 0, big);
  const int n = m->n_neurons;
  for (int p = 0; p < m->n_pops; ++p) {
    const gf_pop *pp = &m->pop[p];
    for (int g = pp->offset; g < pp->offset + pp->size; ++g) {
      xf64(s, &d->u[g]);
      xf64(s, &d->iex[g]);
      xf64(s, &d->iin[g]);
      xf64(s, &d->m[g]);
      xf64(s, &d->itp[g]);
      xf64(s, &d->i0[g]);
      xi32(s, &d->r[g], 0, pp->n_ref);
      xf64(s, &d->buf[g]);
      xf64(s, &d->buf[n + g]);
      xi64(s, &d->since[g], 0, step);
      xi64(s, &d->wake_at[g], step, GF_FOREVER);
      const uint64_t q = xfer(s, d->quiet[g], 1);
      if (s->apply) d->quiet[g] = (uint8_t)q;
      const uint64_t plan = xfer(s, d->plan[g], 1);
      if (s->load && plan > GF_PLAN_FIRE) s->bad = 1;
      if (s->apply) d->plan[g] = (uint8_t)plan;
    }
    for (int w = 0; w < pp->n_words; ++w) {
      uint64_t *word = &d->active[pp->word_off + w];
      const uint64_t v = xfer(s, *word, 8);
      const int bits = pp->size - 64 * w;
      if (s->load && bits < 64 && (v >> bits) != 0) s->bad = 1;
      if (s->apply) *word = v;
      uint64_t *aw = &d->awake[pp->word_off + w];
      const uint64_t a = xfer(s, *aw, 8);
      if (s->load && (a & ~v) != 0) s->bad = 1; /* awake only among the active */
      if (s->apply) *aw = a;
    }
    xf64(s, &d->ref_u[p]);
    xf64(s, &d->ref_iex[p]);
    xf64(s, &d->ref_iin[p]);
    xi32(s, &d->ref_r[p], 0, pp->n_ref);
    xf64(s, &d->bcast[p][0]);
    xf64(s, &d->bcast[p][1]);
    xi32(s, (int32_t *)&d->counts[p], INT32_MIN, INT32_MAX);
    for (int h = 0; h < pp->history; ++h) {
      const int32_t cnt = xi32(s, &d->hist_n[d->hist_n_off[p] + h], 0, pp->size);
      uint16_t *idx = d->hist_idx + pp->hist_off + (size_t)h * pp->size;
      for (int k = 0; k < pp->size; ++k) {
        const uint64_t v = xfer(s, idx[k], 2);
        if (s->load && k < cnt && v >= (uint64_t)pp->size) s->bad = 1;
        if (s->apply) idx[k] = (uint16_t)v;
      }
    }
  }
  for (size_t w = 0; w < (size_t)GF_WHEEL * (size_t)m->total_words; ++w) {
    const uint64_t v = xfer(s, d->wheel[w], 8);
    if (s->apply) d->wheel[w] = v;
  }
  for (int k = 0; k < GF_WHEEL; ++k) xi32(s, &d->wheel_n[k], 0, INT32_MAX);
  for (int i = 0; i < m->n_rng; ++i)
    for (int k = 0; k < 4; ++k) {
      const uint64_t v = xfer(s, d->rng[i].s[k], 8);
      if (s->apply) d->rng[i].s[k] = v;
    }
  for (int i = 0; i < m->n_rng - 1; ++i) {
    xi64(s, &d->pois_next[i], step, INT64_MAX);
    xi32(s, &d->pois_count[i], 1, 1000);
  }
  /* the unread part of the input queue, compacted */
  const size_t cap = m->event_capacity;
  int64_t unread = (int64_t)(d->n_pending - d->head);
  unread = xi64(s, &unread, 0, (int64_t)cap);
  int32_t sorted = d->pending_sorted;
  xi32(s, &sorted, 0, 1);
  for (size_t k = 0; k < cap; ++k) {
    gf_pending zero = {0, 0, 0, 0, 0, GF_PENDING_CAMERA};
    const gf_pending *e = (!s->load && k < (size_t)unread) ? &d->pending[d->head + k] : &zero;
    gf_pending tmp = *e;
    const int64_t t = xi64(s, &tmp.t_us, 0, INT64_MAX / 4);
    xf64(s, &tmp.weight);
    const int32_t target = xi32(s, &tmp.target, 0, 2 * n - 1);
    xi32(s, &tmp.order, INT32_MIN, INT32_MAX);
    const int32_t kind = xi32(s, &tmp.kind, GF_PENDING_CAMERA, GF_PENDING_SPIKE);
    if (s->load && (int64_t)k < unread && !s->bad) { /* out-of-range fields (bad) must not index or overflow */
      tmp.t_us = t;
      tmp.kind = kind;
      tmp.step = gf_pending_step(m, &tmp);
      if (tmp.step < step) s->bad = 1; /* an input due before now would never be read */
      if (kind == GF_PENDING_CAMERA && (target >= n || m->pop[m->pop_of[target]].role != GF_ROLE_SPTC)) s->bad = 1;
      if (s->apply) d->pending[k] = tmp;
    }
  }
  xi32(s, &d->push_order, INT32_MIN, INT32_MAX);
  xi64(s, &d->frame_t_us, -1, INT64_MAX / 4);
  int64_t frame_n = (int64_t)d->frame_n;
  frame_n = xi64(s, &frame_n, 0, (int64_t)cap);
  for (size_t k = 0; k < cap; ++k) {
    int32_t v = (!s->load && k < d->frame_n) ? d->frame_target[k] : 0;
    xi32(s, &v, 0, n - 1);
    if (s->apply) d->frame_target[k] = v;
  }
  xi64(s, &d->last_mot1, GF_NEVER, INT64_MAX);
  xi64(s, &d->last_mot2, GF_NEVER, INT64_MAX);
  xf64(s, &d->rate_slow);
  xf64(s, &d->rate_fast);
  xi32(s, &d->winner, -1, m->pop[m->pop_wta].size - 1);
  xi64(s, &d->spinn_turn_end, 0, INT64_MAX);
  xf64(s, &d->spinn_yaw);
  if (s->apply) {
    d->head = 0;
    d->n_pending = (size_t)unread;
    d->pending_sorted = sorted;
    d->frame_n = (size_t)frame_n;
    for (int p = 0; p < m->n_pops; ++p) {
      int count = 0;
      for (int w = 0; w < m->pop[p].n_words; ++w)
        for (uint64_t v = d->active[m->pop[p].word_off + w]; v; v &= v - 1) ++count;
      d->n_active[p] = count;
      d->n_spikes[p] = 0;
    }
    gf_poisson_minimum(m, d);
    gf_derived_rebuild(m, d);
  }
}

size_t gf_state_size(const gf_model *model) {
  if (!model) return 0;
  /* must match walk() byte for byte (checked by gf_state_save) */
  size_t total = 4 + 4 + 8 + 8;
  for (int p = 0; p < model->n_pops; ++p) {
    const gf_pop *pp = &model->pop[p];
    total += (size_t)pp->size * (10 * 8 + 4 + 1 + 1) + (size_t)pp->n_words * 16 + 5 * 8 + 4 + 4;
    total += (size_t)pp->history * (4 + 2 * (size_t)pp->size);
  }
  total += (size_t)GF_WHEEL * (size_t)model->total_words * 8 + GF_WHEEL * 4;
  total += (size_t)model->n_rng * 32 + (size_t)(model->n_rng - 1) * 12;
  total += 8 + 4 + model->event_capacity * 28 + 4 + 8 + 8 + model->event_capacity * 4;
  total += 8 + 8 + 8 + 8 + 4 + 8 + 8;
  return total;
}

gf_status gf_state_save(const gf_model *model, const gf_data *data, uint8_t *buffer, size_t size) {
  if (!model || !data || !buffer) return GF_ERR_ARG;
  if (size < gf_state_size(model)) return GF_ERR_SIZE;
  io s = {.out = buffer, .size = size};
  walk(model, (gf_data *)data, &s); /* a save pass reads data only */
  return (s.bad || s.pos != gf_state_size(model)) ? GF_ERR_SIZE : GF_OK;
}

int64_t gf_state_time_us(const gf_model *model, const uint8_t *buffer, size_t size) {
  if (!model || !buffer || size != gf_state_size(model)) return -1;
  io s = {.in = buffer, .size = size, .load = 1};
  for (int i = 0; i < 4; ++i)
    if ((uint8_t)xfer(&s, magic[i], 1) != magic[i]) return -1;
  if (xfer(&s, GF_STATE_VERSION, 4) != GF_STATE_VERSION || xfer(&s, fingerprint(model), 8) != fingerprint(model))
    return -1;
  int64_t unused = 0;
  const int64_t step = xi64(&s, &unused, 0, INT64_MAX / 4 / GF_STEP_US); /* a check pass: returns, stores nothing */
  return s.bad ? -1 : step * GF_STEP_US;
}

gf_status gf_state_load(const gf_model *model, gf_data *data, const uint8_t *buffer, size_t size, char *msg,
                        size_t msg_len) {
  if (!model || !data || !buffer) return GF_ERR_ARG;
  const size_t want = gf_state_size(model);
  if (size != want) {
    if (msg && msg_len > 0) snprintf(msg, msg_len, "state: size must be %zu bytes for this model (got %zu)", want, size);
    return GF_ERR_SIZE;
  }
  io s = {.in = buffer, .size = size, .load = 1};
  walk(model, data, &s);
  if (s.bad || s.pos != size) {
    if (msg && msg_len > 0)
      snprintf(msg, msg_len, "state: not a valid state image of this model (format, version, configuration or a value out of range near byte %zu)", s.pos);
    return GF_ERR_SIZE;
  }
  io w = {.in = buffer, .size = size, .load = 1, .apply = 1};
  walk(model, data, &w);
  return GF_OK;
}
