/*
 * Self-checking C tests of the SNN library, meant for the sanitizer builds (ASan + UBSan): every network,
 * profile and input mode runs with random camera input; state save/load round trips; bad configuration
 * values, events, probes and state images are rejected without touching memory out of bounds.
 * Usage: snn_test all          (prints "<n> checks passed", exit status 1 on a failure)
 *        snn_test image FILE   (writes the state image of the NEST network after 0.2 s of random input: the
 *                               build with GF_STATE_BYTE_LOOP must write the same bytes as the memcpy path)
 */
#include "gapfinder/snn.h"
#include "gf_internal.h" /* the state image layout (state_image_fields) */

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int checks, failures;
#define CHECK(cond, ...)                                     \
  do {                                                       \
    ++checks;                                                \
    if (!(cond)) {                                           \
      fprintf(stderr, "FAIL %s:%d: ", __FILE__, __LINE__);   \
      fprintf(stderr, __VA_ARGS__);                          \
      fputc('\n', stderr);                                   \
      failures++;                                            \
    }                                                        \
  } while (0)

static uint64_t rnd_state = 0x9E3779B97F4A7C15ULL;
static uint32_t rnd(void) {
  rnd_state ^= rnd_state << 13;
  rnd_state ^= rnd_state >> 7;
  rnd_state ^= rnd_state << 17;
  return (uint32_t)(rnd_state >> 32);
}

/* Run 0.4 s with random events in 5 ms frames; returns the total spike count. */
static long drive(const gf_model *m, gf_data *d, int width, int height, int64_t until) {
  gf_event ev[400];
  long total = 0;
  uint32_t counts[16];
  char msg[GF_MSG_LEN];
  for (int64_t t = gf_time_us(d); t < until; t += 5000) {
    for (int i = 0; i < 400; ++i) ev[i] = (gf_event){(int32_t)(rnd() % (uint32_t)width), (int32_t)(rnd() % (uint32_t)height), (int32_t)(rnd() % 2), t + (int64_t)(rnd() % 5000)};
    CHECK(gf_push_events(m, d, ev, 400, msg, sizeof msg) == GF_OK, "push: %s", msg);
    CHECK(gf_advance(m, d, t + 5000) == GF_OK, "advance");
    gf_spike_counts(m, d, counts);
    for (int p = 0; p < gf_population_count(m); ++p) total += counts[p];
  }
  return total;
}

/* The routing relies on it: every synapse of a sparse projection reaches the projection's target population, and a
 * convergent one has one synapse per source. */
static void projection_targets(const gf_model *m) {
  for (int k = 0; k < m->n_proj; ++k) {
    const gf_proj *q = &m->proj[k];
    if (q->broadcast) continue;
    const int32_t *rows = m->row_start + q->row_off;
    long outside = 0, not_single = 0;
    for (int i = 0; i < m->pop[q->src].size; ++i) {
      not_single += q->convergent && rows[i + 1] - rows[i] != 1;
      for (int32_t s = rows[i]; s < rows[i + 1]; ++s) {
        const int32_t slot = m->syn_tgt[s], g = slot >= m->n_neurons ? slot - m->n_neurons : slot;
        outside += m->pop_of[g] != q->tgt;
      }
    }
    CHECK(outside == 0 && not_single == 0, "projection %d: %ld synapses outside population %d, %ld convergent rows "
          "not of one synapse", k, outside, q->tgt, not_single);
  }
}

static void configuration(gf_network net, gf_profile prof, gf_input_mode mode) {
  gf_config cfg;
  char msg[GF_MSG_LEN];
  CHECK(gf_config_init(&cfg, net, prof) == GF_OK, "init");
  cfg.input_mode = mode;
  gf_model *m = NULL;
  CHECK(gf_model_create(&cfg, &m, msg, sizeof msg) == GF_OK, "create: %s", msg);
  if (!m) return;
  projection_targets(m);
  gf_data *a = NULL, *b = NULL;
  CHECK(gf_data_create(m, &a) == GF_OK && gf_data_create(m, &b) == GF_OK, "data");
  const int w = 128, h = net == GF_NETWORK_NEST ? 40 : 128;
  gf_spike record[4096];
  gf_record_spikes(a, record, 4096);
  const long spikes = drive(m, a, w, h, 200000);
  CHECK(spikes > 0, "network %d profile %d mode %d is silent", net, prof, mode);
  size_t lost = 0;
  const size_t n_rec = gf_recorded_spikes(a, &lost);
  CHECK(n_rec <= 4096 && (n_rec == 4096 || lost == 0), "record %zu lost %zu", n_rec, lost);
  gf_record_spikes(a, NULL, 0);
  /* save, load into the other instance, continue both: identical images */
  const size_t size = gf_state_size(m);
  uint8_t *img = malloc(size), *img2 = malloc(size);
  CHECK(img && img2, "malloc");
  CHECK(gf_state_save(m, a, img, size) == GF_OK, "save");
  CHECK(gf_state_load(m, b, img, size, msg, sizeof msg) == GF_OK, "load: %s", msg);
  uint64_t saved = rnd_state;
  drive(m, a, w, h, 300000);
  rnd_state = saved;
  drive(m, b, w, h, 300000);
  CHECK(gf_state_save(m, a, img, size) == GF_OK && gf_state_save(m, b, img2, size) == GF_OK, "save 2");
  CHECK(memcmp(img, img2, size) == 0, "continuations differ (network %d profile %d mode %d)", net, prof, mode);
  /* hostile images: random bytes and single flipped bytes never load into garbage */
  for (int k = 0; k < 200; ++k) {
    memcpy(img2, img, size);
    img2[rnd() % size] ^= (uint8_t)(1 + rnd() % 255);
    if (gf_state_load(m, b, img2, size, msg, sizeof msg) == GF_OK) drive(m, b, w, h, gf_time_us(b) + 5000);
  }
  for (size_t i = 0; i < size; ++i) img2[i] = (uint8_t)rnd();
  CHECK(gf_state_load(m, b, img2, size, msg, sizeof msg) != GF_OK, "random image accepted");
  CHECK(gf_state_load(m, b, img, size - 1, msg, sizeof msg) == GF_ERR_SIZE, "short image accepted");
  /* bad events and probes */
  gf_event bad[2] = {{1, 1, 1, gf_time_us(a) + 100}, {w, 0, 1, gf_time_us(a)}};
  CHECK(gf_push_events(m, a, bad, 2, msg, sizeof msg) == GF_ERR_EVENT && strstr(msg, "x"), "bad x: %s", msg);
  bad[1] = (gf_event){0, h, 1, gf_time_us(a)};
  CHECK(gf_push_events(m, a, bad, 2, msg, sizeof msg) == GF_ERR_EVENT && strstr(msg, "y"), "bad y: %s", msg);
  bad[1] = (gf_event){0, 0, -1, gf_time_us(a)};
  CHECK(gf_push_events(m, a, bad, 2, msg, sizeof msg) == GF_ERR_EVENT && strstr(msg, "polarity"), "bad polarity");
  bad[1] = (gf_event){0, 0, 0, -5};
  CHECK(gf_push_events(m, a, bad, 2, msg, sizeof msg) == GF_ERR_EVENT && strstr(msg, "t_us"), "bad time");
  CHECK(gf_inject_spike(m, a, 99, 0, 0, 1.0, gf_time_us(a), msg, sizeof msg) == GF_ERR_ARG, "bad population");
  CHECK(gf_inject_spike(m, a, 0, 100000, 0, 1.0, gf_time_us(a), msg, sizeof msg) == GF_ERR_ARG, "bad neuron");
  gf_neuron_state st;
  CHECK(gf_neuron(m, a, 0, -1, &st) == GF_ERR_ARG, "bad probe");
  CHECK(gf_advance(m, a, gf_time_us(a) - 100) == GF_ERR_TIME, "time backwards");
  free(img);
  free(img2);
  gf_data_free(a);
  gf_data_free(b);
  gf_model_free(m);
}

/* The queue's push counter wraps modulo 2^32 (a day of events at the camera cap): inputs of one step keep their push
 * order across the wrap, so their sum into a neuron has the same bits as without the wrap. */
static void push_order_wraps(void) {
  gf_config cfg;
  char msg[GF_MSG_LEN];
  gf_model *m = NULL;
  gf_data *a = NULL, *b = NULL;
  CHECK(gf_config_init(&cfg, GF_NETWORK_NEST, GF_PROFILE_PAPER) == GF_OK &&
            gf_model_create(&cfg, &m, msg, sizeof msg) == GF_OK && gf_data_create(m, &a) == GF_OK &&
            gf_data_create(m, &b) == GF_OK, "create: %s", msg);
  if (!m || !a || !b) return;
  b->push_order = UINT32_MAX - 1; /* the third input below is pushed as 0 */
  const double w[5] = {0.1, 0.2, 0.3, 1e-3, 7.7}; /* summed in another order, the bits differ */
  gf_data *both[2] = {a, b};
  for (int k = 0; k < 2; ++k)
    for (int i = 0; i < 5; ++i)
      CHECK(gf_inject_spike(m, both[k], 0, 7, 0, w[i], 1000, msg, sizeof msg) == GF_OK, "inject: %s", msg);
  gf_neuron_state sa, sb;
  CHECK(gf_advance(m, a, 1500) == GF_OK && gf_advance(m, b, 1500) == GF_OK, "advance");
  CHECK(gf_neuron(m, a, 0, 7, &sa) == GF_OK && gf_neuron(m, b, 0, 7, &sb) == GF_OK, "probe");
  CHECK(sa.i_ex == sb.i_ex && sa.i_ex > 0, "inputs of one step summed out of push order across the wrap: %.17g vs %.17g",
        sa.i_ex, sb.i_ex);
  gf_data_free(a);
  gf_data_free(b);
  gf_model_free(m);
}

static void bad_configurations(void) {
  gf_config cfg;
  char msg[GF_MSG_LEN];
  gf_config_init(&cfg, GF_NETWORK_NEST, GF_PROFILE_PAPER);
  CHECK(gf_config_set(&cfg, "n_connect", 9, msg, sizeof msg) == GF_ERR_PARAM && strstr(msg, "n_connect") &&
            strstr(msg, "9"), "n_connect: %s", msg);
  CHECK(gf_config_set(&cfg, "nope", 1, msg, sizeof msg) == GF_ERR_PARAM && strstr(msg, "nope"), "unknown");
  for (int i = 0; i < gf_param_count(); ++i) { /* every parameter just outside its range */
    const gf_param_info *p = gf_param(i);
    CHECK(p && p->name && p->unit && p->description && gf_param_index(p->name) == i, "param %d", i);
    gf_config c = cfg;
    c.value[i] = p->max + 1 + (p->max > 0 ? p->max : -p->max);
    gf_model *m = NULL;
    CHECK(gf_model_create(&c, &m, msg, sizeof msg) == GF_ERR_PARAM && strstr(msg, p->name), "%s: %s", p->name, msg);
    gf_model_free(m);
  }
  gf_config c = cfg;
  c.network = (gf_network)7;
  gf_model *m = NULL;
  CHECK(gf_model_create(&c, &m, msg, sizeof msg) == GF_ERR_PARAM && strstr(msg, "network"), "network: %s", msg);
  CHECK(gf_param(-1) == NULL && gf_param(gf_param_count()) == NULL && gf_param_index(NULL) == -1, "lookup");
  CHECK(gf_param_count() <= GF_MAX_PARAMS, "count");
}

/* Random valid configurations (a few parameters anywhere in their ranges) build and run without faults. */
static void random_configurations(void) {
  char msg[GF_MSG_LEN];
  int built = 0;
  for (int iter = 0; iter < 120; ++iter) {
    gf_config cfg;
    gf_config_init(&cfg, iter % 3 == 2 ? GF_NETWORK_SPINNAKER : GF_NETWORK_NEST, iter % 2 ? GF_PROFILE_AUTHORS : GF_PROFILE_PAPER);
    cfg.input_mode = iter % 4 == 1 ? GF_INPUT_DC : GF_INPUT_EVENTS;
    cfg.seed = (uint64_t)iter;
    for (int k = 0; k < 12; ++k) {
      const int i = (int)(rnd() % (uint32_t)gf_param_count());
      const gf_param_info *p = gf_param(i);
      if (strcmp(p->name, "event_capacity") == 0 || strstr(p->name, "delay")) continue; /* keep runs small */
      if (k < 3 && !strstr(p->name, "tau") && !strstr(p->name, "t_ref") && !strstr(p->name, "V_")) continue;
      double v = p->min + (p->max - p->min) * (rnd() / 4294967296.0);
      if (p->is_integer) v = (double)(long long)v;
      if (strstr(p->name, "t_ref") || strstr(p->name, "hold") || strstr(p->name, "window")) v = 0.1 * (double)(long long)(v * 10);
      cfg.value[i] = v;
    }
    gf_model *m = NULL;
    if (gf_model_create(&cfg, &m, msg, sizeof msg) != GF_OK) continue;
    gf_data *d = NULL;
    CHECK(gf_data_create(m, &d) == GF_OK, "data");
    /* the same input through the stepwise reference path gives the same spikes */
    gf_config plain_cfg = cfg;
    plain_cfg.value[gf_param_index("stepwise")] = 1;
    gf_model *plain = NULL;
    gf_data *pd = NULL;
    CHECK(gf_model_create(&plain_cfg, &plain, msg, sizeof msg) == GF_OK && gf_data_create(plain, &pd) == GF_OK, "plain");
    static gf_spike rec_a[20000], rec_b[20000];
    gf_record_spikes(d, rec_a, 20000);
    gf_record_spikes(pd, rec_b, 20000);
    const uint64_t saved = rnd_state;
    const int h = cfg.network == GF_NETWORK_NEST ? 40 : 128;
    drive(m, d, 128, h, 50000);
    rnd_state = saved;
    drive(plain, pd, 128, h, 50000);
    size_t lost_a, lost_b;
    const size_t na = gf_recorded_spikes(d, &lost_a), nb = gf_recorded_spikes(pd, &lost_b);
    const int same = na == nb && lost_a == lost_b && memcmp(rec_a, rec_b, na * sizeof *rec_a) == 0;
    CHECK(same, "configuration %d: %zu spikes, stepwise %zu", iter, na, nb);
    if (!same) { /* name the changed parameters */
      gf_config def;
      gf_config_init(&def, cfg.network, cfg.profile);
      fprintf(stderr, "  network %d profile %d mode %d:", cfg.network, cfg.profile, cfg.input_mode);
      for (int i = 0; i < gf_param_count(); ++i)
        if (cfg.value[i] != def.value[i]) fprintf(stderr, " %s=%g", gf_param(i)->name, cfg.value[i]);
      fputc('\n', stderr);
    }
    gf_record_spikes(d, NULL, 0);
    gf_data_free(pd);
    gf_model_free(plain);
    gf_outputs out;
    gf_get_outputs(m, d, &out);
    CHECK(out.forward_velocity == out.forward_velocity && out.yaw_rate == out.yaw_rate, "outputs are NaN");
    int finite = 1;
    for (int p = 0; p < gf_population_count(m); ++p)
      for (int j = 0; j < gf_population_size(m, p); ++j) {
        gf_neuron_state st;
        gf_neuron(m, d, p, j, &st);
        finite &= isfinite(st.v_m) && isfinite(st.i_ex) && isfinite(st.i_in) && isfinite(st.gain);
      }
    CHECK(finite, "a neuron state is not finite (configuration %d)", iter);
    gf_data_free(d);
    gf_model_free(m);
    ++built;
  }
  CHECK(built >= 10, "only %d random configurations were valid", built);
}

/* Every time constant and capacitance at either end of its range keeps every state finite. */
static void extreme_time_constants(void) {
  char msg[GF_MSG_LEN];
  for (int i = 0; i < gf_param_count(); ++i) {
    const gf_param_info *p = gf_param(i);
    if (strcmp(p->unit, "ms") != 0 && strcmp(p->unit, "pF") != 0) continue;
    if (!strstr(p->name, "tau") && !strstr(p->name, "_C_m")) continue;
    for (int end = 0; end < 2; ++end) {
      gf_config cfg;
      gf_config_init(&cfg, GF_NETWORK_NEST, GF_PROFILE_PAPER);
      cfg.value[i] = end ? p->max : p->min;
      gf_model *m = NULL;
      const int built = gf_model_create(&cfg, &m, msg, sizeof msg) == GF_OK; /* a limit is an allowed value */
      CHECK(built, "%s = %g, its limit, refused: %s", p->name, cfg.value[i], msg);
      if (!built) continue;
      gf_data *d = NULL;
      CHECK(gf_data_create(m, &d) == GF_OK, "data");
      drive(m, d, 128, 40, 60000);
      int finite = 1;
      for (int q = 0; q < gf_population_count(m); ++q)
        for (int j = 0; j < gf_population_size(m, q); ++j) {
          gf_neuron_state st;
          gf_neuron(m, d, q, j, &st);
          finite &= isfinite(st.v_m) && isfinite(st.i_ex) && isfinite(st.i_in);
        }
      CHECK(finite, "%s = %g: a neuron state is not finite", p->name, cfg.value[i]);
      gf_data_free(d);
      gf_model_free(m);
    }
  }
}

/* A state image with one range-checked value out of range is refused with a message naming the value's byte, and
 * leaves the network it was loaded into unchanged. Offsets of the version 4 layout: header (16 bytes), step, then
 * population 0's sections of `size` entries each: u, iex, iin, m, itp, i0 (8 bytes), r (4), buf of both channels,
 * since, wake_at (8), quiet, plan (1). The last neuron of the section is changed. */
static void state_image_fields(void) {
  gf_config cfg;
  char msg[GF_MSG_LEN];
  gf_config_init(&cfg, GF_NETWORK_NEST, GF_PROFILE_PAPER);
  gf_model *m = NULL;
  gf_data *a = NULL, *b = NULL;
  CHECK(gf_model_create(&cfg, &m, msg, sizeof msg) == GF_OK, "create: %s", msg);
  if (!m) return;
  CHECK(gf_data_create(m, &a) == GF_OK && gf_data_create(m, &b) == GF_OK, "data");
  drive(m, a, 128, 40, 100000);
  drive(m, b, 128, 40, 60000);
  const size_t size = gf_state_size(m), k = (size_t)m->pop[0].size, sec = 24;
  const int64_t step = gf_time_us(a) / GF_STEP_US;
  uint8_t *img = malloc(size), *bad = malloc(size), *before = malloc(size), *after = malloc(size);
  CHECK(img && bad && before && after, "malloc");
  CHECK(gf_state_save(m, a, img, size) == GF_OK && gf_state_save(m, b, before, size) == GF_OK, "save");
  const struct {
    const char *field;
    size_t at, width;
    uint64_t value;
  } cases[] = {
      {"step", 16, 8, (uint64_t)-1},
      {"r above n_ref", sec + 48 * k, 4, (uint64_t)m->pop[0].n_ref + 1},
      {"r negative", sec + 48 * k, 4, 0xffffffffu},
      {"since after step", sec + 68 * k, 8, (uint64_t)step + 1},
      {"wake_at before step", sec + 76 * k, 8, (uint64_t)step - 1},
      {"plan", sec + 85 * k, 1, GF_PLAN_FIRE + 1},
  };
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
    const size_t at = cases[c].at + (cases[c].at == 16 ? 0 : (k - 1) * cases[c].width);
    memcpy(bad, img, size);
    for (size_t i = 0; i < cases[c].width; ++i) bad[at + i] = (uint8_t)(cases[c].value >> (8 * i));
    msg[0] = 0;
    const gf_status st = gf_state_load(m, b, bad, size, msg, sizeof msg);
    char where[64];
    snprintf(where, sizeof where, "at byte %zu)", at);
    CHECK(st == GF_ERR_SIZE && strstr(msg, where), "%s: status %d, message '%s' (want %s)", cases[c].field, (int)st,
          msg, where);
    CHECK(gf_state_save(m, b, after, size) == GF_OK && memcmp(after, before, size) == 0,
          "%s: a refused image changed the network", cases[c].field);
  }
  CHECK(gf_state_load(m, b, img, size, msg, sizeof msg) == GF_OK, "the untouched image: %s", msg);
  CHECK(gf_state_save(m, b, after, size) == GF_OK && memcmp(after, img, size) == 0, "reload differs");
  free(img);
  free(bad);
  free(before);
  free(after);
  gf_data_free(a);
  gf_data_free(b);
  gf_model_free(m);
}

static int write_image(const char *path) {
  gf_config cfg;
  char msg[GF_MSG_LEN];
  gf_model *m = NULL;
  gf_data *d = NULL;
  if (gf_config_init(&cfg, GF_NETWORK_NEST, GF_PROFILE_PAPER) != GF_OK ||
      gf_model_create(&cfg, &m, msg, sizeof msg) != GF_OK || gf_data_create(m, &d) != GF_OK)
    return 1;
  drive(m, d, 128, 40, 200000);
  const size_t size = gf_state_size(m);
  uint8_t *img = malloc(size);
  FILE *f = fopen(path, "wb");
  const int ok = img && f && gf_state_save(m, d, img, size) == GF_OK && fwrite(img, 1, size, f) == size;
  if (f) fclose(f);
  free(img);
  gf_data_free(d);
  gf_model_free(m);
  return ok && !failures ? 0 : 1;
}

int main(int argc, char **argv) {
  if (argc == 3 && strcmp(argv[1], "image") == 0) return write_image(argv[2]);
  if (argc < 2 || strcmp(argv[1], "all") != 0) {
    fprintf(stderr, "usage: snn_test all | snn_test image FILE\n");
    return 2;
  }
  bad_configurations();
  push_order_wraps();
  random_configurations();
  extreme_time_constants();
  state_image_fields();
  configuration(GF_NETWORK_NEST, GF_PROFILE_PAPER, GF_INPUT_EVENTS);
  configuration(GF_NETWORK_NEST, GF_PROFILE_AUTHORS, GF_INPUT_DC);
  configuration(GF_NETWORK_NEST, GF_PROFILE_AUTHORS, GF_INPUT_EVENTS);
  configuration(GF_NETWORK_SPINNAKER, GF_PROFILE_AUTHORS, GF_INPUT_DC);
  configuration(GF_NETWORK_SPINNAKER, GF_PROFILE_PAPER, GF_INPUT_EVENTS);
  if (failures) {
    fprintf(stderr, "%d of %d checks failed\n", failures, checks);
    return 1;
  }
  printf("%d checks passed\n", checks);
  return 0;
}
