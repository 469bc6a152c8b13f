/* Building the immutable model: populations with their propagators, and every connection row of the
 * tables as index formulas (spec 3.2 for the NEST network, 5 for the SpiNNaker network). */
#include "gf_internal.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define GF_H_MS (GF_STEP_US * 1e-3)

/* Growable synapse lists used only while the model is built. */
typedef struct builder {
  gf_model *m;
  int32_t *src, *tgt;
  double *w;
  long n, cap;
  int failed;
} builder;

static int steps_of(double ms) { return (int)lround(ms / GF_H_MS); }

/* Exact-integration propagator of iaf_psc_exp from current to membrane over a span h (spec 1.2). */
double gf_propagator_21(double tau_syn, double tau_m, double c_m, double h) {
  if (tau_syn == tau_m) return h / c_m * exp(-h / tau_m);
  /* NEST's cancellation-free form; over long spans of a short time constant exp underflows while
   * expm1 overflows, and the plain difference of the two exponentials is exact enough there */
  const double p = -tau_m / (c_m * (1 - tau_m / tau_syn)) * exp(-h / tau_syn) * expm1(h * (1 / tau_syn - 1 / tau_m));
  if (isfinite(p)) return p;
  return tau_syn * tau_m / ((tau_m - tau_syn) * c_m) * (exp(-h / tau_m) - exp(-h / tau_syn));
}

static int add_pop(gf_model *m, const char *name, gf_kind kind, gf_pop_role role, int block, int size) {
  const double *np = m->par + block;
  gf_pop *p = &m->pop[m->n_pops];
  const double h = GF_H_MS;
  p->name = name;
  p->offset = m->n_neurons;
  p->size = size;
  p->kind = kind;
  p->role = role;
  p->p22 = exp(-h / np[GF_NP_TAU_M]);
  p->p11ex = exp(-h / np[GF_NP_TAU_EX]);
  p->p11in = exp(-h / np[GF_NP_TAU_IN]);
  p->p20 = np[GF_NP_TAU_M] / np[GF_NP_C_M] * (1 - p->p22);
  p->p21ex = gf_propagator_21(np[GF_NP_TAU_EX], np[GF_NP_TAU_M], np[GF_NP_C_M], h);
  p->p21in = gf_propagator_21(np[GF_NP_TAU_IN], np[GF_NP_TAU_M], np[GF_NP_C_M], h);
  p->e_l = np[GF_NP_E_L];
  p->theta = np[GF_NP_V_TH] - np[GF_NP_E_L];
  p->u_reset = np[GF_NP_V_RESET] - np[GF_NP_E_L];
  p->u_init = np[GF_NP_V_M] - np[GF_NP_E_L];
  p->i_e = 0;
  p->n_ref = steps_of(np[GF_NP_T_REF]);
  p->gain_reset = m->par[P_TDE_GAIN_RESET];
  p->semd_scale = m->par[P_SEMD_SCALE];
  p->tau_m = np[GF_NP_TAU_M];
  p->tau_ex = np[GF_NP_TAU_EX];
  p->tau_in = np[GF_NP_TAU_IN];
  p->c_m = np[GF_NP_C_M];
  gf_pop_tables(p);
  p->n_words = (size + 63) / 64;
  p->word_off = m->total_words;
  m->total_words += p->n_words;
  m->n_neurons += size;
  return m->n_pops++;
}

static void push_syn(builder *b, int src_local, int tgt_global, double w) {
  if (b->failed) return;
  if (b->n == b->cap) {
    const long cap = b->cap ? 2 * b->cap : 4096;
    int32_t *s = realloc(b->src, (size_t)cap * sizeof *s);
    if (s) b->src = s;
    int32_t *t = realloc(b->tgt, (size_t)cap * sizeof *t);
    if (t) b->tgt = t;
    double *ww = realloc(b->w, (size_t)cap * sizeof *ww);
    if (ww) b->w = ww;
    if (!s || !t || !ww) {
      b->failed = 1;
      return;
    }
    b->cap = cap;
  }
  b->src[b->n] = src_local;
  b->tgt[b->n] = tgt_global;
  b->w[b->n] = w;
  b->n++;
}

/* Sparse synapse between local indices. iaf_psc_exp targets take the channel from the sign of w;
 * TDE targets get it from the role (trigger = excitatory, facilitator = inhibitory channel, w > 0). */
static void syn(builder *b, int src, int tgt_pop, int tgt, double w) {
  const gf_model *m = b->m;
  push_syn(b, src, (w > 0 ? GF_CH_EX : GF_CH_IN) * m->n_neurons + m->pop[tgt_pop].offset + tgt, w);
}

static void tde_syn(builder *b, int src, int tgt_pop, int tgt, int ch, double w) {
  const gf_model *m = b->m;
  push_syn(b, src, ch * m->n_neurons + m->pop[tgt_pop].offset + tgt, w);
}

static void begin_proj(builder *b) { b->n = 0; }

/* The next projection slot, registered as leaving src_pop; NULL (and the build failed) when the table is full. */
static gf_proj *new_proj(builder *b, int src_pop, int tgt_pop, int delay) {
  gf_model *m = b->m;
  if (b->failed || m->n_proj >= GF_MAX_PROJ) {
    b->failed = 1;
    return NULL;
  }
  gf_proj *p = &m->proj[m->n_proj];
  memset(p, 0, sizeof *p);
  p->src = src_pop;
  p->tgt = tgt_pop;
  p->delay = delay;
  m->out[src_pop][m->n_out[src_pop]++] = m->n_proj++;
  return p;
}

/* Turn the collected (src, tgt, w) triples into compressed rows of a new sparse projection. */
static void finish_proj(builder *b, int src_pop, int tgt_pop, int delay, long *row_cap, long *syn_cap) {
  gf_model *m = b->m;
  gf_proj *p = new_proj(b, src_pop, tgt_pop, delay);
  if (!p) return;
  const int n_src = m->pop[src_pop].size;
  if (m->n_rows + n_src + 1 > *row_cap || m->n_syn + b->n > *syn_cap) {
    while (m->n_rows + n_src + 1 > *row_cap) *row_cap = *row_cap ? 2 * *row_cap : 4096;
    while (m->n_syn + b->n > *syn_cap) *syn_cap = *syn_cap ? 2 * *syn_cap : 4096;
    int32_t *rs = realloc(m->row_start, (size_t)*row_cap * sizeof *rs);
    if (rs) m->row_start = rs;
    int32_t *st = realloc(m->syn_tgt, (size_t)*syn_cap * sizeof *st);
    if (st) m->syn_tgt = st;
    double *sw = realloc(m->syn_w, (size_t)*syn_cap * sizeof *sw);
    if (sw) m->syn_w = sw;
    if (!rs || !st || !sw) {
      b->failed = 1;
      return;
    }
  }
  p->row_off = (int)m->n_rows;
  int32_t *rows = m->row_start + m->n_rows;
  for (int i = 0; i <= n_src; ++i) rows[i] = 0;
  for (long k = 0; k < b->n; ++k) rows[b->src[k] + 1]++;
  rows[0] = (int32_t)m->n_syn;
  for (int i = 0; i < n_src; ++i) rows[i + 1] += rows[i];
  /* stable fill: synapses of one source keep their generation order */
  for (long k = 0; k < b->n; ++k) {
    const int32_t slot = rows[b->src[k]]++;
    m->syn_tgt[slot] = b->tgt[k];
    m->syn_w[slot] = b->w[k];
  }
  for (int i = n_src; i > 0; --i) rows[i] = rows[i - 1];
  rows[0] = (int32_t)m->n_syn;
  p->convergent = b->n == n_src && m->pop[tgt_pop].size < n_src;
  for (int i = 0; i < n_src && p->convergent; ++i)
    p->convergent = rows[i + 1] - rows[i] == 1 && m->syn_w[rows[i]] == m->syn_w[rows[0]];
  if (p->convergent) p->weight = m->syn_w[rows[0]];
  m->n_syn += b->n;
  m->n_syn_table += b->n;
  m->n_rows += n_src + 1;
}

/* All-to-all (or one-to-all) projection of a single weight: replaced by a population sum (spec 3.4). */
static void broadcast(builder *b, int src_pop, int tgt_pop, double w, int delay) {
  gf_model *m = b->m;
  gf_proj *p = new_proj(b, src_pop, tgt_pop, delay);
  if (!p) return;
  p->broadcast = 1;
  p->ch = w > 0 ? GF_CH_EX : GF_CH_IN;
  p->weight = w;
  m->n_syn_table += (long)m->pop[src_pop].size * m->pop[tgt_pop].size;
}

static void add_poisson(gf_model *m, int tgt_pop, double rate_hz, double w) {
  gf_poisson *s = &m->poisson[m->n_poisson++];
  s->tgt_pop = tgt_pop;
  s->tgt_first = m->pop[tgt_pop].offset;
  s->n = m->pop[tgt_pop].size;
  s->weight = w;
  s->lambda = rate_hz * GF_H_MS * 1e-3;
  s->p_zero = exp(-s->lambda);
  s->p_some = -expm1(-s->lambda);
  s->log_p_zero = -s->lambda;
  s->rng_off = m->n_rng;
  s->n_words = (s->n + 63) / 64;
  s->cal_off = m->total_pois_words;
  m->total_pois_words += GF_CALENDAR * s->n_words;
  m->n_rng += s->n;
  m->n_syn_table += s->n;
}

/* INT -> WTA: the banded inverse kernel, truncated at the edges (C7-C10b). */
static void int_wta_kernel(builder *b, int int_pop, int wta_pop, long *rc, long *sc) {
  const gf_model *m = b->m;
  const int n = m->pop[wta_pop].size;
  const int reach = (int)m->par[P_N_CONNECT];
  begin_proj(b);
  for (int c = 0; c < n; ++c)
    for (int d = -reach; d <= reach; ++d)
      if (c + d >= 0 && c + d < n) syn(b, c, wta_pop, c + d, m->par[P_W_INT_WTA_0 + abs(d)]);
  finish_proj(b, int_pop, wta_pop, 1, rc, sc);
}

static void wta_lateral(builder *b, int wta_pop, long *rc, long *sc) {
  const gf_model *m = b->m;
  const int n = m->pop[wta_pop].size;
  begin_proj(b);
  for (int c = 0; c < n; ++c)
    for (int d = -1; d <= 1; d += 2)
      if (c + d >= 0 && c + d < n) syn(b, c, wta_pop, c + d, m->par[P_W_WTA_LATERAL]);
  finish_proj(b, wta_pop, wta_pop, 1, rc, sc);
}

static void build_nest(builder *b, long *rc, long *sc) {
  gf_model *m = b->m;
  const double *v = m->par;
  const int mot = (int)v[P_MOT_SIZE];
  const int sptc = add_pop(m, "SPTC", GF_KIND_IAF, GF_ROLE_SPTC, P_SPTC_E_L, 64 * 20);
  const int tde_lr = add_pop(m, "TDE_LR", GF_KIND_TDE_NEST, GF_ROLE_OTHER, P_TDE_E_L, 64 * 20);
  const int tde_rl = add_pop(m, "TDE_RL", GF_KIND_TDE_NEST, GF_ROLE_OTHER, P_TDE_E_L, 64 * 20);
  const int int_lr = add_pop(m, "INT_LR", GF_KIND_IAF, GF_ROLE_OTHER, P_INT_E_L, 64);
  const int int_rl = add_pop(m, "INT_RL", GF_KIND_IAF, GF_ROLE_OTHER, P_INT_E_L, 64);
  const int wta = add_pop(m, "WTA", GF_KIND_IAF, GF_ROLE_WTA, P_WTA_E_L, 64);
  const int mot1 = add_pop(m, "MOT1", GF_KIND_IAF, GF_ROLE_MOT1, P_MOT_E_L, mot);
  const int mot2 = add_pop(m, "MOT2", GF_KIND_IAF, GF_ROLE_MOT2, P_MOT_E_L, mot);
  const int gi = add_pop(m, "GI", GF_KIND_IAF, GF_ROLE_OTHER, P_GI_E_L, 1);
  const int ofi = add_pop(m, "OFI", GF_KIND_IAF, GF_ROLE_OFI, P_OFI_E_L, 1);
  const int et = add_pop(m, "ET", GF_KIND_IAF, GF_ROLE_OTHER, P_ET_E_L, 1);
  const int d_tde = steps_of(v[P_SPTC_TDE_DELAY]);
  const double w_o2o = v[P_W_TDE_O2O], w_nb = v[P_W_TDE_NB];

  /* C2, C3: left-right, trigger one-to-one, facilitator from the left neighbour (no row wrap, OQ-5) */
  begin_proj(b);
  for (int s = 0; s < 1280; ++s) tde_syn(b, s, tde_lr, s, GF_CH_EX, w_o2o);
  for (int r = 0; r < 20; ++r)
    for (int c = 0; c < 63; ++c) tde_syn(b, 64 * r + c, tde_lr, 64 * r + c + 1, GF_CH_IN, w_nb);
  finish_proj(b, sptc, tde_lr, d_tde, rc, sc);
  /* C4, C5: right-left, mirrored (OQ-4) or as printed (roles swapped) */
  const int printed = v[P_TDE_PRINTED] != 0;
  begin_proj(b);
  for (int s = 0; s < 1280; ++s) tde_syn(b, s, tde_rl, s, printed ? GF_CH_IN : GF_CH_EX, w_o2o);
  for (int r = 0; r < 20; ++r)
    for (int c = 0; c < 63; ++c) tde_syn(b, 64 * r + c + 1, tde_rl, 64 * r + c, printed ? GF_CH_EX : GF_CH_IN, w_nb);
  finish_proj(b, sptc, tde_rl, d_tde, rc, sc);
  /* C6: column integration; C7-C10b: inverse kernel; C11: optic-flow integrator */
  const int tdes[2] = {tde_lr, tde_rl}, ints[2] = {int_lr, int_rl};
  for (int x = 0; x < 2; ++x) {
    begin_proj(b);
    for (int s = 0; s < 1280; ++s) syn(b, s, ints[x], s % 64, v[P_W_TDE_INT]);
    finish_proj(b, tdes[x], ints[x], 1, rc, sc);
    int_wta_kernel(b, ints[x], wta, rc, sc);
    broadcast(b, ints[x], ofi, v[P_W_INT_OFI], 1);
  }
  /* C12-C15: WTA -> MOT1 (left half) and MOT2 (its mirror) */
  const int sat = (int)v[P_MOT_SAT_COLUMNS], sat_k = (int)v[P_MOT_SAT_TARGET], off = (int)v[P_MOT_OFFSET];
  const int mirror = (int)v[P_MOT2_MIRROR];
  begin_proj(b);
  for (int c = 0; c < 32; ++c) syn(b, c, mot1, c < sat ? sat_k : 2 * c + off, v[P_W_WTA_MOT]);
  finish_proj(b, wta, mot1, 1, rc, sc);
  begin_proj(b);
  for (int c = 0; c < 32; ++c) {
    if (c < sat)
      syn(b, 63 - c, mot2, sat_k, v[P_W_WTA_MOT]);
    else if (mirror - c < 64)
      syn(b, mirror - c, mot2, 2 * c + off, v[P_W_WTA_MOT]);
  }
  finish_proj(b, wta, mot2, 1, rc, sc);
  broadcast(b, wta, gi, v[P_W_WTA_GI], 1);     /* C16 */
  wta_lateral(b, wta, rc, sc);                 /* C29 */
  begin_proj(b);                               /* C17 */
  syn(b, 0, mot1, (int)v[P_ET_MOT_TARGET], v[P_W_ET_MOT]);
  finish_proj(b, et, mot1, 1, rc, sc);
  broadcast(b, et, gi, v[P_W_ET_GI], 1);       /* C18 */
  broadcast(b, gi, et, v[P_W_GI_ET], 1);       /* C19 */
  broadcast(b, gi, wta, v[P_W_GI_WTA], 1);     /* C20 */
  const int mots[2] = {mot1, mot2};
  for (int a = 0; a < 2; ++a) {
    broadcast(b, mots[a], wta, v[P_W_MOT_WTA], 1);        /* C21 */
    broadcast(b, mots[a], et, v[P_W_MOT_ET], 1);          /* C22 */
    broadcast(b, mots[a], mots[1 - a], v[P_W_MOT_MOT], 1); /* C23 */
    broadcast(b, mots[a], sptc, v[P_W_MOT_SPTC], 1);      /* C24 */
    begin_proj(b);                                        /* C25: the chain */
    for (int k = 0; k + 1 < mot; ++k) syn(b, k, mots[a], k + 1, v[P_W_MOT_CHAIN]);
    finish_proj(b, mots[a], mots[a], steps_of(v[P_MOT_CHAIN_DELAY]), rc, sc);
    begin_proj(b);                                        /* C26: self-inhibition */
    for (int k = 0; k < mot; ++k) syn(b, k, mots[a], k, v[P_W_MOT_SELF]);
    finish_proj(b, mots[a], mots[a], 1, rc, sc);
  }
  add_poisson(m, wta, v[P_POISSON_RATE], v[P_W_POIS_WTA]);  /* C27 */
  add_poisson(m, et, v[P_ET_POISSON_RATE], v[P_W_POIS_ET]); /* C28 */
  m->cam_width = 128;
  m->cam_height = 40;
  m->pop_sptc = sptc;
  m->pop_wta = wta;
  m->pop_mot1 = mot1;
  m->pop_mot2 = mot2;
  m->pop_ofi = ofi;
}

/* The SpiNNaker robot network (spec 5): two polarity pathways of 32x32 SPTC and two sEMD populations
 * each (motion along the sensor's y axis), one INT of 32 rows, WTA -> SPTC inhibition, no MOT/ET/OFI. */
static void build_spinnaker(builder *b, long *rc, long *sc) {
  gf_model *m = b->m;
  const double *v = m->par;
  static const char *sptc_names[2] = {"SPTC_OFF", "SPTC_ON"};
  static const char *tde_names[2][2] = {{"TDE_TB_OFF", "TDE_BT_OFF"}, {"TDE_TB_ON", "TDE_BT_ON"}};
  int sptc[2], tde[2][2];
  for (int pol = 1; pol >= 0; --pol) sptc[pol] = add_pop(m, sptc_names[pol], GF_KIND_IAF, GF_ROLE_SPTC, P_SPTC_E_L, 1024);
  for (int pol = 1; pol >= 0; --pol)
    for (int dir = 0; dir < 2; ++dir)
      tde[pol][dir] = add_pop(m, tde_names[pol][dir], GF_KIND_TDE_SPINN, GF_ROLE_OTHER, P_TDE_E_L, 1024);
  const int intp = add_pop(m, "INT", GF_KIND_IAF, GF_ROLE_OTHER, P_INT_E_L, 32);
  const int wta = add_pop(m, "WTA", GF_KIND_IAF, GF_ROLE_WTA, P_WTA_E_L, 32);
  const int gi = add_pop(m, "GI", GF_KIND_IAF, GF_ROLE_OTHER, P_GI_E_L, 1);
  const int d_tde = steps_of(v[P_SPTC_TDE_DELAY]);
  const double w_o2o = v[P_W_TDE_O2O], w_nb = v[P_W_TDE_NB];
  const int printed = v[P_TDE_PRINTED] != 0;
  for (int pol = 1; pol >= 0; --pol) {
    /* top-bottom: trigger one-to-one, facilitator from the row above (mirrored, OQ-4); printed: swapped */
    begin_proj(b);
    for (int s = 0; s < 1024; ++s) tde_syn(b, s, tde[pol][0], s, printed ? GF_CH_IN : GF_CH_EX, w_o2o);
    for (int s = 0; s + 32 < 1024; ++s) tde_syn(b, s, tde[pol][0], s + 32, printed ? GF_CH_EX : GF_CH_IN, w_nb);
    finish_proj(b, sptc[pol], tde[pol][0], d_tde, rc, sc);
    /* bottom-top: trigger one-to-one, facilitator from the row below */
    begin_proj(b);
    for (int s = 0; s < 1024; ++s) tde_syn(b, s, tde[pol][1], s, GF_CH_EX, w_o2o);
    for (int s = 0; s + 32 < 1024; ++s) tde_syn(b, s + 32, tde[pol][1], s, GF_CH_IN, w_nb);
    finish_proj(b, sptc[pol], tde[pol][1], d_tde, rc, sc);
    for (int dir = 0; dir < 2; ++dir) {
      begin_proj(b);
      for (int s = 0; s < 1024; ++s) syn(b, s, intp, s / 32, v[P_W_TDE_INT]);
      finish_proj(b, tde[pol][dir], intp, 1, rc, sc);
    }
  }
  int_wta_kernel(b, intp, wta, rc, sc);
  wta_lateral(b, wta, rc, sc);
  broadcast(b, wta, gi, v[P_W_WTA_GI], 1);
  broadcast(b, gi, wta, v[P_W_GI_WTA], 1);
  for (int pol = 1; pol >= 0; --pol) broadcast(b, wta, sptc[pol], v[P_W_WTA_SPTC], 1);
  add_poisson(m, wta, v[P_POISSON_RATE], v[P_W_POIS_WTA]);
  m->cam_width = 128;
  m->cam_height = 128;
  m->pop_sptc = sptc[1];
  m->pop_wta = wta;
  m->pop_mot1 = m->pop_mot2 = m->pop_ofi = -1;
  const double focal = 64.0 / tan(v[P_SPINN_HALF_FOV] * 3.14159265358979323846 / 180.0);
  for (int c = 0; c < 32; ++c) m->spinn_turn_angle[c] = atan((62.0 - 4.0 * c) / focal);
}

/* Pixel -> SPTC map (C1: 2x2 macropixels; SpiNNaker: 4x4 per polarity). */
static int build_pixel_map(gf_model *m) {
  const int w = m->cam_width, h = m->cam_height;
  m->pixel_target = malloc((size_t)w * h * 2 * sizeof *m->pixel_target);
  if (!m->pixel_target) return 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int pol = 0; pol < 2; ++pol) {
        int32_t t;
        if (m->cfg.network == GF_NETWORK_NEST)
          t = m->pop[m->pop_sptc].offset + 64 * (y / 2) + x / 2;
        else
          t = m->pop[pol ? 0 : 1].offset + 32 * (y / 4) + x / 4;
        m->pixel_target[2 * (y * w + x) + pol] = t;
      }
  m->n_syn_table += (long)w * h * (m->cfg.network == GF_NETWORK_NEST ? 1 : 2);
  return 1;
}

/* Spike history for delayed projections: each source population keeps its last (max delay - 1) steps. */
static void plan_history(gf_model *m) {
  m->total_hist = 0;
  for (int p = 0; p < m->n_pops; ++p) {
    int dmax = 1;
    for (int k = 0; k < m->n_out[p]; ++k)
      if (m->proj[m->out[p][k]].delay > dmax) dmax = m->proj[m->out[p][k]].delay;
    m->pop[p].history = dmax - 1;
    m->pop[p].hist_off = m->total_hist;
    m->total_hist += (dmax - 1) * m->pop[p].size;
  }
}

gf_status gf_model_create(const gf_config *cfg, gf_model **model, char *msg, size_t msg_len) {
  if (!cfg || !model) return GF_ERR_ARG;
  *model = NULL;
  const gf_status st = gf_config_validate(cfg, msg, msg_len);
  if (st != GF_OK) return st;
  gf_model *m = calloc(1, sizeof *m);
  if (!m) return GF_ERR_NOMEM;
  m->cfg = *cfg;
  memcpy(m->par, cfg->value, sizeof m->par);
  /* populations first (the neuron count fixes the buffer layout), then the projections */
  builder b = {.m = m};
  long row_cap = 0, syn_cap = 0;
  if (cfg->network == GF_NETWORK_NEST)
    build_nest(&b, &row_cap, &syn_cap);
  else
    build_spinnaker(&b, &row_cap, &syn_cap);
  free(b.src);
  free(b.tgt);
  free(b.w);
  if (b.failed || !build_pixel_map(m)) {
    gf_model_free(m);
    if (msg && msg_len > 0) snprintf(msg, msg_len, "out of memory while building the network");
    return GF_ERR_NOMEM;
  }
  plan_history(m);
  m->pop_of = malloc((size_t)m->n_neurons);
  if (!m->pop_of) {
    gf_model_free(m);
    return GF_ERR_NOMEM;
  }
  for (int p = 0; p < m->n_pops; ++p) memset(m->pop_of + m->pop[p].offset, p, (size_t)m->pop[p].size);
  m->word_pop = malloc((size_t)m->total_words);
  if (!m->word_pop) {
    gf_model_free(m);
    return GF_ERR_NOMEM;
  }
  for (int p = 0; p < m->n_pops; ++p) memset(m->word_pop + m->pop[p].word_off, p, (size_t)m->pop[p].n_words);
  m->used_words = (m->total_words + 63) / 64;
  const double *v = m->par;
  m->dvs_delay = steps_of(v[P_DVS_DELAY]);
  m->dc_window = steps_of(v[P_DC_WINDOW]);
  m->dc_cap = (int)v[P_DC_EVENT_CAP];
  m->dc_amplitude = v[P_DC_AMPLITUDE];
  m->event_capacity = (size_t)v[P_EVENT_CAPACITY];
  m->rate_decay_slow = exp(-GF_H_MS / v[P_RATE_TAU_SLOW]);
  m->rate_decay_fast = exp(-GF_H_MS / v[P_RATE_TAU_FAST]);
  m->rate_norm = 1000.0 / (v[P_RATE_TAU_SLOW] - v[P_RATE_TAU_FAST]);
  m->turn_hold_steps = steps_of(v[P_TURN_HOLD]);
  m->quiet_tol = v[P_QUIET_TOLERANCE];
  m->stepwise = v[P_STEPWISE] != 0;
  for (int p = 0; p < m->n_pops; ++p) {
    gf_pop *pp = &m->pop[p];
    /* a neuron at rest without input stays at rest only below threshold */
    pp->always_step = m->stepwise || pp->theta <= 0 || pp->i_e != 0;
    pp->refractory_sleep = !pp->always_step && pp->n_ref > 0 && pp->n_ref + 1 < GF_WHEEL;
    pp->cal_off = -1;
    if (!pp->always_step && pp->kind != GF_KIND_IAF) {
      pp->cal_off = m->total_cal_words;
      m->total_cal_words += GF_CALENDAR * pp->n_words;
    }
  }
  m->n_rng += 1; /* the mode N subsampling stream */
  *model = m;
  return GF_OK;
}

void gf_model_free(gf_model *model) {
  if (!model) return;
  free(model->row_start);
  free(model->syn_tgt);
  free(model->syn_w);
  free(model->pixel_target);
  free(model->pop_of);
  free(model->word_pop);
  free(model);
}

size_t gf_event_capacity(const gf_model *model) { return model ? model->event_capacity : 0; }
int gf_neuron_count(const gf_model *model) { return model ? model->n_neurons : 0; }
long gf_synapse_count(const gf_model *model) { return model ? model->n_syn_table : 0; }
int gf_population_count(const gf_model *model) { return model ? model->n_pops : 0; }

const char *gf_population_name(const gf_model *model, int population) {
  return (model && population >= 0 && population < model->n_pops) ? model->pop[population].name : NULL;
}

int gf_population_size(const gf_model *model, int population) {
  return (model && population >= 0 && population < model->n_pops) ? model->pop[population].size : 0;
}

/* Peak of the membrane response to a unit exponential current (time of the maximum in closed form). */
static double response_peak(double tau_syn, double tau_m, double c_m) {
  const double t = tau_syn == tau_m ? tau_m : tau_syn * tau_m / (tau_m - tau_syn) * log(tau_m / tau_syn);
  return gf_propagator_21(tau_syn, tau_m, c_m, t);
}

/* The least current i with e22[k] * u_reset + q21ex[k] * i >= theta, rounded as the membrane value after k free
 * iterations is (next_crossing), so that comparing a current with it decides that inequality exactly. The rounded
 * value only grows with i: the quotient brackets it, then bisection on the doubles. */
static double least_current(const gf_pop *p, int k) {
  const double a = p->e22[k] * p->u_reset, q = p->q21ex[k], guess = (p->theta - a) / q;
  if (!(q > 0) || !isfinite(guess)) return INFINITY;
  double hi = guess, lo = guess;
  for (double stride = fabs(guess) * 1e-9 + DBL_MIN; !(a + q * hi >= p->theta); stride *= 2)
    if (!isfinite(hi += stride)) return INFINITY;
  for (double stride = fabs(guess) * 1e-9 + DBL_MIN; a + q * lo >= p->theta; stride *= 2)
    if (!isfinite(lo -= stride)) return -INFINITY;
  for (double mid = lo + (hi - lo) / 2; mid > lo && mid < hi; mid = lo + (hi - lo) / 2) {
    if (a + q * mid >= p->theta) hi = mid;
    else lo = mid;
  }
  return hi;
}

void gf_pop_tables(gf_pop *p) {
  for (int k = 0; k <= GF_PROP_TABLE; ++k) {
    const double t = k * GF_H_MS;
    p->e22[k] = exp(-t / p->tau_m);
    p->e11ex[k] = exp(-t / p->tau_ex);
    p->e11in[k] = exp(-t / p->tau_in);
    p->q21ex[k] = k ? gf_propagator_21(p->tau_ex, p->tau_m, p->c_m, t) : 0;
    p->q21in[k] = k ? gf_propagator_21(p->tau_in, p->tau_m, p->c_m, t) : 0;
  }
  p->peak_ex = response_peak(p->tau_ex, p->tau_m, p->c_m);
  p->peak_in = response_peak(p->tau_in, p->tau_m, p->c_m);
  p->e11ex_ref =
      p->n_ref <= GF_PROP_TABLE ? p->e11ex[p->n_ref] : exp(-(double)p->n_ref * (GF_STEP_US * 1e-3) / p->tau_ex);
  p->fold_span = 0;
  while (p->fold_span < GF_PROP_TABLE / 2 && p->e22[p->fold_span + 1] > 0.05 && p->e11in[p->fold_span + 1] > 0.05)
    ++p->fold_span;
  p->reset_need[0] = INFINITY;
  for (int k = 1; k < GF_CALENDAR; ++k) {
    const double need = least_current(p, k);
    p->reset_need[k] = need < p->reset_need[k - 1] ? need : p->reset_need[k - 1];
  }
}
