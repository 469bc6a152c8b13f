/*
 * Benchmark of the SNN (NEST network, profile P, mode E, one core): simulated seconds per wall second
 * without input, with a drifting 20-degree square-wave grating at 5 Hz, and at the camera cap
 * (1000 random events per 5 ms frame). Prints `key: value` lines (read by `cosim bench snn`).
 * Each scenario runs RUN_REPS times from reset, the same work each time; `rtf` is the best repetition per wall second,
 * `rtf_median` the median one, `rtf_cpu` the best per CPU second of this process: on a shared machine whose speed
 * changes within a second the best repetition is the one least disturbed.
 * Then the state image: median time of a save and of a load (into another instance) of the network's state after the
 * last scenario with one frame of camera events queued.
 * Usage: snn_bench [seconds_scale [scenario]]; with a scenario (empty, grating5hz, cap, state) only that one runs
 * and the stepwise reference is skipped (for instruction counts: valgrind --tool=callgrind snn_bench 0.25 cap).
 */
#define _POSIX_C_SOURCE 199309L
#include "gapfinder/snn.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

enum { W = 128, H = 40, FRAME_US = 5000 };

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static uint64_t lcg_state = 88172645463325252ULL;
static uint32_t next_rand(void) {
  lcg_state ^= lcg_state << 13;
  lcg_state ^= lcg_state >> 7;
  lcg_state ^= lcg_state << 17;
  return (uint32_t)(lcg_state >> 32);
}

/* Brightness (0/1) of pixel column x of a square-wave grating of 20-degree period drifting at 5 Hz,
 * pixel centres spread uniformly over 140 degrees. */
static int grating(int x, double t_s) {
  const double angle = (x + 0.5) * 140.0 / W;
  const double phase = angle / 20.0 - 5.0 * t_s;
  return (phase - floor(phase)) < 0.5;
}

typedef enum { SCEN_EMPTY, SCEN_GRATING, SCEN_CAP } scenario;

static double cpu_s(void) { return (double)clock() / CLOCKS_PER_SEC; }

/* Returns simulated seconds per wall second; *per_cpu: per CPU second of this process (the machine may be
 * shared, then the wall figure is lower). */
static double run(const gf_model *m, gf_data *d, scenario sc, double seconds, long *n_events, double *per_cpu) {
  static gf_event ev[W * H + 1000];
  int prev[W];
  for (int x = 0; x < W; ++x) prev[x] = grating(x, 0);
  gf_reset(m, d);
  lcg_state = 88172645463325252ULL;
  const long frames = (long)(seconds * 1e6 / FRAME_US);
  *n_events = 0;
  const double t0 = now_s(), c0 = cpu_s();
  for (long f = 0; f < frames; ++f) {
    const int64_t t = (int64_t)f * FRAME_US;
    size_t n = 0;
    if (sc == SCEN_GRATING) {
      for (int x = 0; x < W; ++x) {
        const int b = grating(x, t * 1e-6);
        if (b == prev[x]) continue;
        prev[x] = b;
        for (int y = 0; y < H; ++y) ev[n++] = (gf_event){x, y, b, t};
      }
    } else if (sc == SCEN_CAP) {
      for (; n < 1000; ++n) ev[n] = (gf_event){(int32_t)(next_rand() % W), (int32_t)(next_rand() % H), 1, t};
    }
    char msg[GF_MSG_LEN];
    if (n && gf_push_events(m, d, ev, n, msg, sizeof msg) != GF_OK) {
      fprintf(stderr, "push: %s\n", msg);
      exit(1);
    }
    *n_events += (long)n;
    gf_advance(m, d, t + FRAME_US);
  }
  *per_cpu = seconds / (cpu_s() - c0);
  return seconds / (now_s() - t0);
}

static int by_value(const void *a, const void *b) {
  const double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

enum { RUN_REPS = 5, STEPWISE_REPS = 3 };

typedef struct repeated {
  double best, median, best_cpu; /* simulated s per wall s (best, median repetition), per CPU s (best) */
} repeated;

static repeated run_repeated(const gf_model *m, gf_data *d, scenario sc, double seconds, int reps, long *n_events) {
  double wall[RUN_REPS], best_cpu = 0;
  for (int i = 0; i < reps; ++i) {
    double per_cpu;
    wall[i] = run(m, d, sc, seconds, n_events, &per_cpu);
    if (per_cpu > best_cpu) best_cpu = per_cpu;
  }
  qsort(wall, (size_t)reps, sizeof *wall, by_value);
  return (repeated){wall[reps - 1], wall[reps / 2], best_cpu};
}

/* Median wall time of gf_state_save and gf_state_load of d's state, with 1000 events of the next frame queued. */
static int state_times(const gf_model *m, gf_data *d) {
  enum { REPS = 201 };
  static gf_event ev[1000];
  static double save_us[REPS], load_us[REPS];
  char msg[GF_MSG_LEN];
  for (int i = 0; i < 1000; ++i)
    ev[i] = (gf_event){(int32_t)(next_rand() % W), (int32_t)(next_rand() % H), 1, gf_time_us(d) + i % FRAME_US};
  const size_t size = gf_state_size(m);
  uint8_t *image = malloc(size);
  gf_data *other = NULL;
  if (!image || gf_push_events(m, d, ev, 1000, msg, sizeof msg) != GF_OK || gf_data_create(m, &other) != GF_OK) {
    fprintf(stderr, "state: %s\n", msg);
    return 0;
  }
  for (int r = 0; r < REPS; ++r) {
    const double t0 = now_s();
    const gf_status saved = gf_state_save(m, d, image, size);
    const double t1 = now_s();
    if (saved != GF_OK || gf_state_load(m, other, image, size, msg, sizeof msg) != GF_OK) {
      fprintf(stderr, "state: %s\n", msg);
      return 0;
    }
    save_us[r] = 1e6 * (t1 - t0);
    load_us[r] = 1e6 * (now_s() - t1);
  }
  qsort(save_us, REPS, sizeof *save_us, by_value);
  qsort(load_us, REPS, sizeof *load_us, by_value);
  printf("snn.state_save_us: %.1f\n", save_us[REPS / 2]);
  printf("snn.state_load_us: %.1f\n", load_us[REPS / 2]);
  fflush(stdout);
  gf_data_free(other);
  free(image);
  return 1;
}

static int create(int stepwise, gf_model **m, gf_data **d) {
  gf_config cfg;
  char msg[GF_MSG_LEN];
  gf_config_init(&cfg, GF_NETWORK_NEST, GF_PROFILE_PAPER);
  if (gf_config_set(&cfg, "stepwise", stepwise, msg, sizeof msg) != GF_OK ||
      gf_model_create(&cfg, m, msg, sizeof msg) != GF_OK || gf_data_create(*m, d) != GF_OK) {
    fprintf(stderr, "create: %s\n", msg);
    return 0;
  }
  return 1;
}

int main(int argc, char **argv) {
  const double scale = argc > 1 ? atof(argv[1]) : 1.0;
  const char *only = argc > 2 ? argv[2] : NULL;
  gf_model *m;
  gf_data *d;
  if (!create(0, &m, &d)) return 1;
  printf("snn.neurons: %d\n", gf_neuron_count(m));
  printf("snn.synapses: %ld\n", gf_synapse_count(m));
  printf("snn.state_bytes: %zu\n", gf_state_size(m));
  fflush(stdout);
  static const struct { const char *name; scenario sc; double seconds; } runs[] = {
      {"empty", SCEN_EMPTY, 20}, {"grating5hz", SCEN_GRATING, 4}, {"cap", SCEN_CAP, 2}};
  double grating_cpu = 0;
  for (size_t i = 0; i < sizeof runs / sizeof runs[0]; ++i) {
    if (only && strcmp(only, runs[i].name) != 0) continue;
    long n_events;
    const repeated r = run_repeated(m, d, runs[i].sc, runs[i].seconds * scale, only ? 1 : RUN_REPS, &n_events);
    printf("snn.%s.rtf: %.1f\n", runs[i].name, r.best);
    printf("snn.%s.rtf_median: %.1f\n", runs[i].name, r.median);
    printf("snn.%s.rtf_cpu: %.1f\n", runs[i].name, r.best_cpu);
    printf("snn.%s.events_per_s: %.0f\n", runs[i].name, n_events / (runs[i].seconds * scale));
    fflush(stdout);
    if (runs[i].sc == SCEN_GRATING) grating_cpu = r.best_cpu;
  }
  if ((!only || strcmp(only, "state") == 0) && !state_times(m, d)) return 1;
  gf_data_free(d);
  gf_model_free(m);
  if (only) return 0;
  /* reference in the same run: the plain stepwise path (every neuron at every step, as NEST does) */
  if (!create(1, &m, &d)) return 1;
  long n_events;
  const repeated r = run_repeated(m, d, SCEN_GRATING, 1.0 * scale, STEPWISE_REPS, &n_events);
  printf("snn.grating5hz.stepwise_rtf: %.1f\n", r.best);
  printf("snn.grating5hz.stepwise_rtf_cpu: %.1f\n", r.best_cpu);
  printf("snn.grating5hz.speedup_over_stepwise: %.1f\n", grating_cpu / r.best_cpu);
  gf_data_free(d);
  gf_model_free(m);
  return 0;
}
