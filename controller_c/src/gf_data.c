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
  /* cells on cache-line boundaries (64 bytes spare; aligned_alloc is missing from some C libraries) */
  d->cell_block = calloc(n + 1, sizeof *d->cell);
  if (d->cell_block)
    d->cell = (gf_cell *)((uint8_t *)d->cell_block + (GF_LINE - (uintptr_t)d->cell_block % GF_LINE) % GF_LINE);
  d->i0 = calloc(n, sizeof *d->i0);
  d->buf = calloc(2 * n, sizeof *d->buf);
  d->active = calloc((size_t)model->total_words, sizeof *d->active);
  d->awake = calloc((size_t)model->total_words, sizeof *d->awake);
  d->wheel = calloc((size_t)GF_WHEEL * (size_t)model->total_words, sizeof *d->wheel);
  d->wheel_used = calloc((size_t)GF_WHEEL * (size_t)model->used_words, sizeof *d->wheel_used);
  d->firing = calloc((size_t)model->total_words, sizeof *d->firing);
  d->inbox = calloc((size_t)model->total_words, sizeof *d->inbox);
  d->cal = calloc((size_t)model->total_cal_words + 1, sizeof *d->cal);
  d->spikes = calloc(n, sizeof *d->spikes);
  d->hist_idx = calloc((size_t)model->total_hist + 1, sizeof *d->hist_idx);
  d->hist_n = calloc((size_t)slots + 1, sizeof *d->hist_n);
  d->rng = calloc((size_t)model->n_rng, sizeof *d->rng);
  d->pois_next = calloc((size_t)model->n_rng, sizeof *d->pois_next);
  d->pois_count = calloc((size_t)model->n_rng, sizeof *d->pois_count);
  d->pois_cal = calloc((size_t)model->total_pois_words + 1, sizeof *d->pois_cal);
  d->pending = calloc(cap, sizeof *d->pending);
  d->scratch = calloc(cap, sizeof *d->scratch);
  d->frame_target = calloc(cap, sizeof *d->frame_target);
  d->dc_next = calloc(n, 1);
  d->hits = calloc(2 * n, sizeof *d->hits);
  d->hit_list = calloc(2 * n, sizeof *d->hit_list);
  if (!d->cell || !d->i0 || !d->buf || !d->active || !d->awake || !d->wheel || !d->wheel_used || !d->firing || !d->inbox || !d->cal || !d->spikes ||
      !d->hist_idx || !d->hist_n || !d->rng || !d->pois_next || !d->pois_count || !d->pois_cal || !d->pending || !d->scratch ||
      !d->frame_target || !d->dc_next || !d->hits || !d->hit_list) {
    gf_data_free(d);
    return GF_ERR_NOMEM;
  }
  gf_reset(model, d);
  *data = d;
  return GF_OK;
}

void gf_data_free(gf_data *d) {
  if (!d) return;
  free(d->cell_block);
  free(d->i0);
  free(d->buf);
  free(d->active);
  free(d->awake);
  free(d->wheel);
  free(d->wheel_used);
  free(d->firing);
  free(d->inbox);
  free(d->cal);
  free(d->spikes);
  free(d->hist_idx);
  free(d->hist_n);
  free(d->rng);
  free(d->pois_next);
  free(d->pois_count);
  free(d->pois_cal);
  free(d->pending);
  free(d->scratch);
  free(d->frame_target);
  free(d->dc_next);
  free(d->hits);
  free(d->hit_list);
  free(d);
}

void gf_reset(const gf_model *model, gf_data *d) {
  if (!model || !d) return;
  const size_t n = (size_t)model->n_neurons;
  d->step = 0;
  for (size_t i = 0; i < n; ++i) d->cell[i] = (gf_cell){.wake_at = GF_FOREVER};
  memset(d->i0, 0, n * sizeof *d->i0);
  memset(d->buf, 0, 2 * n * sizeof *d->buf);
  memset(d->active, 0, (size_t)model->total_words * sizeof *d->active);
  memset(d->awake, 0, (size_t)model->total_words * sizeof *d->awake);
  memset(d->wheel, 0, (size_t)GF_WHEEL * (size_t)model->total_words * sizeof *d->wheel);
  memset(d->wheel_used, 0, (size_t)GF_WHEEL * (size_t)model->used_words * sizeof *d->wheel_used);
  memset(d->wheel_n, 0, sizeof d->wheel_n);
  memset(d->firing, 0, (size_t)model->total_words * sizeof *d->firing);
  memset(d->inbox, 0, (size_t)model->total_words * sizeof *d->inbox);
  memset(d->cal, 0, (size_t)model->total_cal_words * sizeof *d->cal);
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
        d->cell[g].u = model->pop[p].u_init;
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
 * Layout (version 4), little-endian on every host: a header (magic, version, model fingerprint) and the step;
 * per population each per-neuron field as one section (all u, then all iex, ...), its bitmaps, reference and
 * spike history; then the wheel, the random streams, the input queue (one section per field) and the read-out.
 * One routine walks the layout in three passes: save (memory to image), check (reads the image only and applies
 * every range rule, so that a rejected image changes nothing) and apply (image to memory, after the check). On a
 * little-endian host an array moves as one memcpy, and a check is a tight loop over its section of the image. */

enum { GF_STATE_VERSION = 4, GF_STATE_HEADER = 16 };
static const uint8_t magic[4] = {'G', 'F', 'S', 'N'};

/* GF_STATE_BYTE_LOOP takes the byte-by-byte path on any host (snn_test_byte_loop checks it writes the same image). */
#if !defined(GF_STATE_BYTE_LOOP) && defined(__BYTE_ORDER__) && defined(__ORDER_LITTLE_ENDIAN__) && \
    __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
enum { host_le = 1 };
#else
enum { host_le = 0 }; /* big-endian or unknown: byte by byte */
#endif

_Static_assert(sizeof(gf_rng) == 4 * sizeof(uint64_t), "the random streams are saved as one section of words");

typedef enum pass { PASS_SAVE, PASS_CHECK, PASS_APPLY } pass;

typedef struct io {
  uint8_t *out;      /* PASS_SAVE */
  const uint8_t *in; /* PASS_CHECK, PASS_APPLY */
  size_t pos, size;
  pass pass;
  int bad;
  size_t bad_at; /* image offset of the first value that failed */
} io;

static uint64_t image_le64(const uint8_t *p) {
  uint64_t v = 0;
  if (host_le) memcpy(&v, p, sizeof v);
  else
    for (int b = 0; b < 8; ++b) v |= (uint64_t)p[b] << (8 * b);
  return v;
}

static uint32_t image_le32(const uint8_t *p) {
  uint32_t v = 0;
  if (host_le) memcpy(&v, p, sizeof v);
  else
    for (int b = 0; b < 4; ++b) v |= (uint32_t)p[b] << (8 * b);
  return v;
}

static uint16_t image_le16(const uint8_t *p) { return (uint16_t)(p[0] | p[1] << 8); }

/* A host value of `width` (1, 2, 4 or 8) bytes, widened; and back. */
static uint64_t host_get(const uint8_t *p, size_t width) {
  uint8_t v1;
  uint16_t v2;
  uint32_t v4;
  uint64_t v8;
  switch (width) {
  case 1: memcpy(&v1, p, 1); return v1;
  case 2: memcpy(&v2, p, 2); return v2;
  case 4: memcpy(&v4, p, 4); return v4;
  default: memcpy(&v8, p, 8); return v8;
  }
}

static void host_set(uint8_t *p, uint64_t v, size_t width) {
  const uint8_t v1 = (uint8_t)v;
  const uint16_t v2 = (uint16_t)v;
  const uint32_t v4 = (uint32_t)v;
  switch (width) {
  case 1: memcpy(p, &v1, 1); break;
  case 2: memcpy(p, &v2, 2); break;
  case 4: memcpy(p, &v4, 4); break;
  default: memcpy(p, &v, 8); break;
  }
}

/* On a little-endian host: `count` values of `width` bytes from `src` to `dst`, `src_step` and `dst_step` bytes
 * apart; the copies of constant width compile to single moves (the neuron fields are strided in memory). */
static void copy_le(uint8_t *dst, size_t dst_step, const uint8_t *src, size_t src_step, size_t count, size_t width) {
  if (src_step == width && dst_step == width) {
    memcpy(dst, src, count * width);
    return;
  }
  for (size_t i = 0; i < count; ++i, dst += dst_step, src += src_step) {
    if (width == 8) memcpy(dst, src, 8);
    else if (width == 4) memcpy(dst, src, 4);
    else memcpy(dst, src, width);
  }
}

/* `count` values of `width` bytes, `stride` bytes apart in memory from `mem`, to consecutive little-endian image
 * bytes at `out` (image_put) or back (image_get). */
static void image_put(uint8_t *out, const uint8_t *mem, size_t stride, size_t count, size_t width) {
  if (host_le) {
    copy_le(out, width, mem, stride, count, width);
    return;
  }
  for (size_t i = 0; i < count; ++i, mem += stride, out += width) {
    const uint64_t v = host_get(mem, width);
    for (size_t b = 0; b < width; ++b) out[b] = (uint8_t)(v >> (8 * b));
  }
}

static void image_get(uint8_t *mem, const uint8_t *in, size_t stride, size_t count, size_t width) {
  if (host_le) {
    copy_le(mem, stride, in, width, count, width);
    return;
  }
  for (size_t i = 0; i < count; ++i, mem += stride, in += width) {
    uint64_t v = 0;
    for (size_t b = 0; b < width; ++b) v |= (uint64_t)in[b] << (8 * b);
    host_set(mem, v, width);
  }
}

/* The index of the first of `count` image values outside lo..hi (or above hi), or count if there is none. */
static size_t image_find_i64(const uint8_t *p, size_t count, int64_t lo, int64_t hi) {
  for (size_t i = 0; i < count; ++i) {
    const int64_t v = (int64_t)image_le64(p + 8 * i);
    if (v < lo || v > hi) return i;
  }
  return count;
}

static size_t image_find_i32(const uint8_t *p, size_t count, int32_t lo, int32_t hi) {
  for (size_t i = 0; i < count; ++i) {
    const int32_t v = (int32_t)image_le32(p + 4 * i);
    if (v < lo || v > hi) return i;
  }
  return count;
}

static size_t image_find_u16(const uint8_t *p, size_t count, uint16_t hi) {
  for (size_t i = 0; i < count; ++i)
    if (image_le16(p + 2 * i) > hi) return i;
  return count;
}

static size_t image_find_u8(const uint8_t *p, size_t count, uint8_t hi) {
  for (size_t i = 0; i < count; ++i)
    if (p[i] > hi) return i;
  return count;
}

static void fail(io *s, size_t at) {
  if (!s->bad) s->bad_at = at;
  s->bad = 1;
}

/* The next section of `count` values of `width` bytes. Save: the first `used` from memory (`stride` bytes apart
 * from `mem`), zeros after them. Apply: the first `used` into memory. Returns the section's image bytes, NULL
 * past the image's end or after a failed check (nothing is then moved or checked). */
static const uint8_t *section(io *s, void *mem, size_t stride, size_t used, size_t count, size_t width) {
  const size_t len = count * width;
  if (s->bad || len > s->size - s->pos) {
    fail(s, s->pos);
    return NULL;
  }
  const size_t at = s->pos;
  s->pos += len;
  if (s->pass == PASS_SAVE) {
    image_put(s->out + at, mem, stride, used, width);
    memset(s->out + at + used * width, 0, (count - used) * width);
    return s->out + at;
  }
  if (s->pass == PASS_APPLY) image_get(mem, s->in + at, stride, used, width);
  return s->in + at;
}

/* A contiguous array saved whole. */
static const uint8_t *values(io *s, void *mem, size_t count, size_t width) {
  return section(s, mem, width, count, count, width);
}

/* One field of `count` consecutive neuron records, saved whole as a column. */
static const uint8_t *column(io *s, void *field, size_t count, size_t width) {
  return section(s, field, sizeof(gf_cell), count, count, width);
}

/* Range checks of a section (check pass only). The failing value is compared with its bounds once more here:
 * libFuzzer's comparison tracing then sees it (the image_find_* scans are not traced in the fuzz targets). */
static void check_i64(io *s, const uint8_t *p, size_t count, int64_t lo, int64_t hi) {
  if (s->pass != PASS_CHECK || !p) return;
  const size_t i = image_find_i64(p, count, lo, hi);
  if (i == count) return;
  const int64_t v = (int64_t)image_le64(p + 8 * i);
  if (v < lo || v > hi) fail(s, (size_t)(p - s->in) + 8 * i);
}

static void check_i32(io *s, const uint8_t *p, size_t count, int32_t lo, int32_t hi) {
  if (s->pass != PASS_CHECK || !p) return;
  const size_t i = image_find_i32(p, count, lo, hi);
  if (i == count) return;
  const int32_t v = (int32_t)image_le32(p + 4 * i);
  if (v < lo || v > hi) fail(s, (size_t)(p - s->in) + 4 * i);
}

static void check_u16(io *s, const uint8_t *p, size_t count, uint16_t hi) {
  if (s->pass != PASS_CHECK || !p) return;
  const size_t i = image_find_u16(p, count, hi);
  if (i < count && image_le16(p + 2 * i) > hi) fail(s, (size_t)(p - s->in) + 2 * i);
}

static void check_u8(io *s, const uint8_t *p, size_t count, uint8_t hi) {
  if (s->pass != PASS_CHECK || !p) return;
  const size_t i = image_find_u8(p, count, hi);
  if (i < count && p[i] > hi) fail(s, (size_t)(p - s->in) + i);
}

/* One checked value; returns it (from the image in the check pass, 0 if it failed). */
static int64_t item_i64(io *s, int64_t *p, int64_t lo, int64_t hi) {
  const uint8_t *b = values(s, p, 1, 8);
  if (s->pass != PASS_CHECK) return *p;
  check_i64(s, b, 1, lo, hi);
  return s->bad ? 0 : (int64_t)image_le64(b);
}

static int32_t item_i32(io *s, int32_t *p, int32_t lo, int32_t hi) {
  const uint8_t *b = values(s, p, 1, 4);
  if (s->pass != PASS_CHECK) return *p;
  check_i32(s, b, 1, lo, hi);
  return s->bad ? 0 : (int32_t)image_le32(b);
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

/* The header an image of this model starts with: magic, version, fingerprint. */
static void header(const gf_model *m, uint8_t h[GF_STATE_HEADER]) {
  const uint32_t version = GF_STATE_VERSION;
  const uint64_t print = fingerprint(m);
  memcpy(h, magic, 4);
  image_put(h + 4, (const uint8_t *)&version, 4, 1, 4);
  image_put(h + 8, (const uint8_t *)&print, 8, 1, 8);
}

/* The population's per-neuron fields, bitmaps, reference and history. */
static void walk_pop(const gf_model *m, gf_data *d, io *s, int p, int64_t step) {
  const gf_pop *pp = &m->pop[p];
  const size_t k = (size_t)pp->size, words = (size_t)pp->n_words, hist = (size_t)pp->history;
  const int g = pp->offset;
  gf_cell *c = d->cell + g;
  column(s, &c->u, k, 8);
  column(s, &c->iex, k, 8);
  column(s, &c->iin, k, 8);
  column(s, &c->m, k, 8);
  column(s, &c->itp, k, 8);
  values(s, d->i0 + g, k, 8);
  check_i32(s, column(s, &c->r, k, 4), k, 0, pp->n_ref);
  values(s, d->buf + g, k, 8);
  values(s, d->buf + m->n_neurons + g, k, 8);
  check_i64(s, column(s, &c->since, k, 8), k, 0, step);
  check_i64(s, column(s, &c->wake_at, k, 8), k, step, GF_FOREVER);
  column(s, &c->quiet, k, 1);
  check_u8(s, column(s, &c->plan, k, 1), k, GF_PLAN_FIRE);
  const uint8_t *active = values(s, d->active + pp->word_off, words, 8);
  const uint8_t *awake = values(s, d->awake + pp->word_off, words, 8);
  if (s->pass == PASS_CHECK && awake)
    for (size_t w = 0; w < words; ++w) {
      const uint64_t v = image_le64(active + 8 * w), a = image_le64(awake + 8 * w);
      const size_t bits = k - 64 * w;
      if (bits < 64 && (v >> bits) != 0) fail(s, (size_t)(active - s->in) + 8 * w); /* no bits past the end */
      if ((a & ~v) != 0) fail(s, (size_t)(awake - s->in) + 8 * w); /* awake only among the active */
    }
  values(s, &d->ref_u[p], 1, 8);
  values(s, &d->ref_iex[p], 1, 8);
  values(s, &d->ref_iin[p], 1, 8);
  item_i32(s, &d->ref_r[p], 0, pp->n_ref);
  values(s, d->bcast[p], 2, 8);
  values(s, &d->counts[p], 1, 4);
  const uint8_t *hist_n = values(s, d->hist_n + d->hist_n_off[p], hist, 4);
  check_i32(s, hist_n, hist, 0, pp->size);
  const uint8_t *hist_idx = values(s, d->hist_idx + pp->hist_off, hist * k, 2);
  if (s->pass == PASS_CHECK && hist_idx) /* the spikes of each step are local indices */
    for (size_t h = 0; h < hist; ++h)
      check_u16(s, hist_idx + 2 * k * h, image_le32(hist_n + 4 * h), (uint16_t)(k - 1));
}

static void walk(const gf_model *m, gf_data *d, io *s) {
  uint8_t head[GF_STATE_HEADER];
  header(m, head);
  const uint8_t *in_head = values(s, head, GF_STATE_HEADER, 1); /* apply: overwrites the local copy only */
  if (s->pass == PASS_CHECK && in_head && memcmp(in_head, head, GF_STATE_HEADER) != 0) fail(s, 0);
  if (s->bad) return;
  const int64_t step = item_i64(s, &d->step, 0, INT64_MAX / 4);
  const int n = m->n_neurons;
  for (int p = 0; p < m->n_pops; ++p) walk_pop(m, d, s, p, step);
  values(s, d->wheel, (size_t)GF_WHEEL * (size_t)m->total_words, 8);
  check_i32(s, values(s, d->wheel_n, GF_WHEEL, 4), GF_WHEEL, 0, INT32_MAX);
  values(s, d->rng, 4 * (size_t)m->n_rng, 8);
  const size_t sources = (size_t)(m->n_rng - 1);
  check_i64(s, values(s, d->pois_next, sources, 8), sources, step, INT64_MAX);
  check_i32(s, values(s, d->pois_count, sources, 4), sources, 1, 1000);
  /* the unread part of the input queue, compacted: one section per field */
  const size_t cap = m->event_capacity;
  int64_t unread = (int64_t)(d->n_pending - d->head);
  unread = item_i64(s, &unread, 0, (int64_t)cap);
  int32_t sorted = d->pending_sorted;
  item_i32(s, &sorted, 0, 1);
  const size_t used = (size_t)unread;
  gf_pending *queue = d->pending + (s->pass == PASS_SAVE && used ? d->head : 0);
  const size_t stride = sizeof *queue;
  const uint8_t *t_us = section(s, &queue->t_us, stride, used, cap, 8);
  section(s, &queue->weight, stride, used, cap, 8);
  const uint8_t *target = section(s, &queue->target, stride, used, cap, 4);
  section(s, &queue->order, stride, used, cap, 4);
  const uint8_t *kind = section(s, &queue->kind, stride, used, cap, 4);
  check_i64(s, t_us, cap, 0, INT64_MAX / 4);
  check_i32(s, target, cap, 0, 2 * n - 1);
  check_i32(s, kind, cap, GF_PENDING_CAMERA, GF_PENDING_SPIKE);
  if (s->pass == PASS_CHECK && !s->bad) /* only with fields in range: they index and add below */
    for (size_t k = 0; k < used; ++k) {
      const gf_pending e = {.t_us = (int64_t)image_le64(t_us + 8 * k), .target = (int32_t)image_le32(target + 4 * k),
                            .kind = (int32_t)image_le32(kind + 4 * k)};
      if (gf_pending_step(m, &e) < step) fail(s, (size_t)(t_us - s->in) + 8 * k); /* due before now: never read */
      if (e.kind == GF_PENDING_CAMERA && (e.target >= n || m->pop[m->pop_of[e.target]].role != GF_ROLE_SPTC))
        fail(s, (size_t)(target - s->in) + 4 * k);
    }
  if (s->pass == PASS_APPLY)
    for (size_t k = 0; k < used; ++k) queue[k].step = gf_pending_step(m, &queue[k]);
  values(s, &d->push_order, 1, 4);
  item_i64(s, &d->frame_t_us, -1, INT64_MAX / 4);
  int64_t frame_n = (int64_t)d->frame_n;
  frame_n = item_i64(s, &frame_n, 0, (int64_t)cap);
  check_i32(s, section(s, d->frame_target, 4, (size_t)frame_n, cap, 4), cap, 0, n - 1);
  item_i64(s, &d->last_mot1, GF_NEVER, INT64_MAX);
  item_i64(s, &d->last_mot2, GF_NEVER, INT64_MAX);
  values(s, &d->rate_slow, 1, 8);
  values(s, &d->rate_fast, 1, 8);
  item_i32(s, &d->winner, -1, m->pop[m->pop_wta].size - 1);
  item_i64(s, &d->spinn_turn_end, 0, INT64_MAX);
  values(s, &d->spinn_yaw, 1, 8);
  if (s->pass == PASS_APPLY) {
    d->head = 0;
    d->n_pending = used;
    d->pending_sorted = sorted;
    d->frame_n = (size_t)frame_n;
    for (int p = 0; p < m->n_pops; ++p) {
      int count = 0;
      for (int w = 0; w < m->pop[p].n_words; ++w)
        for (uint64_t v = d->active[m->pop[p].word_off + w]; v; v &= v - 1) ++count;
      d->n_active[p] = count;
      d->n_spikes[p] = 0;
    }
    gf_poisson_plan(m, d);
    gf_derived_rebuild(m, d);
  }
}

size_t gf_state_size(const gf_model *model) {
  if (!model) return 0;
  /* must match walk() byte for byte (checked by gf_state_save) */
  size_t total = GF_STATE_HEADER + 8;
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
  io s = {.out = buffer, .size = size, .pass = PASS_SAVE};
  walk(model, (gf_data *)data, &s); /* a save pass reads data only */
  return (s.bad || s.pos != gf_state_size(model)) ? GF_ERR_SIZE : GF_OK;
}

int64_t gf_state_time_us(const gf_model *model, const uint8_t *buffer, size_t size) {
  if (!model || !buffer || size != gf_state_size(model)) return -1;
  uint8_t head[GF_STATE_HEADER];
  header(model, head);
  if (memcmp(buffer, head, GF_STATE_HEADER) != 0) return -1;
  const int64_t step = (int64_t)image_le64(buffer + GF_STATE_HEADER);
  return (step < 0 || step > INT64_MAX / 4 / GF_STEP_US) ? -1 : step * GF_STEP_US;
}

gf_status gf_state_load(const gf_model *model, gf_data *data, const uint8_t *buffer, size_t size, char *msg,
                        size_t msg_len) {
  if (!model || !data || !buffer) return GF_ERR_ARG;
  const size_t want = gf_state_size(model);
  if (size != want) {
    if (msg && msg_len > 0) snprintf(msg, msg_len, "state: size must be %zu bytes for this model (got %zu)", want, size);
    return GF_ERR_SIZE;
  }
  io s = {.in = buffer, .size = size, .pass = PASS_CHECK};
  walk(model, data, &s);
  if (s.bad || s.pos != size) {
    if (msg && msg_len > 0) {
      if (s.bad && s.bad_at == 0)
        snprintf(msg, msg_len, "state: not a valid state image of this model (format, version or configuration differ)");
      else
        snprintf(msg, msg_len, "state: not a valid state image of this model (a value out of range at byte %zu)",
                 s.bad ? s.bad_at : s.pos);
    }
    return GF_ERR_SIZE;
  }
  io w = {.in = buffer, .size = size, .pass = PASS_APPLY};
  walk(model, data, &w);
  return GF_OK;
}
