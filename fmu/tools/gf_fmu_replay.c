/*
 * gf_fmu_replay -- drives the SNN core directly (no FMI) with a recorded event file, the reference the FMUs are
 * checked against, and turns a recording into FMPy input files.
 *
 *   gf_fmu_replay run EVENTS.csv OUT.csv [options]     outputs per communication point (the FMU's output names)
 *   gf_fmu_replay input 2|3 EVENTS.csv IN.csv [options] FMPy/fmusim input file for the FMI 2.0 / 3.0 FMU
 *   gf_fmu_replay bench EVENTS.csv [options]            microseconds per communication step, direct C API
 *
 * options: --step-us N (5000)  --stop-us N (2000000)  --repeat N (bench, 3)  --set NAME=VALUE (run/bench; NAME is
 *          a parameter of the core's table or network, profile, input_mode, seed)
 *
 * EVENTS.csv: header t_us,x,y,polarity, then one event per line, absolute time [us], sorted by time. The events
 * of step [t0, t0 + step) are pushed with their absolute times before the core advances to t0 + step, exactly
 * as the FMU does with t0 + events.t_us.
 */
#define _POSIX_C_SOURCE 199309L /* clock_gettime: CPU time of the process, robust on a shared machine */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gapfinder/snn.h"
#include "gf_fmu_populations.h"
#include "gf_fmu_variables.h"

static const char *const population_names[] = {GF_FMU_POPULATION_NAMES};
enum { POPULATIONS = GF_FMU_POPULATION_COUNT, MAX_SETS = 64 };

typedef struct options {
  int64_t step_us, stop_us;
  int repeat;
  int n_sets;
  const char *sets[MAX_SETS];
} options;

typedef struct recording {
  gf_event *events;
  size_t count;
} recording;

static int fail(const char *what, const char *detail) {
  fprintf(stderr, "gf_fmu_replay: %s%s%s\n", what, detail ? ": " : "", detail ? detail : "");
  return 1;
}

static int read_recording(const char *path, recording *rec) {
  FILE *f = fopen(path, "r");
  if (!f) return fail("cannot read", path);
  char line[256];
  size_t capacity = 4096, lineno = 1;
  rec->count = 0;
  rec->events = malloc(capacity * sizeof *rec->events);
  if (!rec->events || !fgets(line, sizeof line, f) || strncmp(line, "t_us,x,y,polarity", 17) != 0) {
    fclose(f);
    return fail("event file must start with the header t_us,x,y,polarity", path);
  }
  while (fgets(line, sizeof line, f)) {
    lineno++;
    long long t;
    int x, y, p;
    if (sscanf(line, "%lld,%d,%d,%d", &t, &x, &y, &p) != 4) {
      fprintf(stderr, "gf_fmu_replay: %s line %zu: expected t_us,x,y,polarity (got %s)\n", path, lineno, line);
      fclose(f);
      return 1;
    }
    if (rec->count > 0 && t < rec->events[rec->count - 1].t_us) {
      fprintf(stderr, "gf_fmu_replay: %s line %zu: t_us = %lld is before the previous event\n", path, lineno, t);
      fclose(f);
      return 1;
    }
    if (rec->count == capacity) {
      gf_event *grown = realloc(rec->events, 2 * capacity * sizeof *grown);
      if (!grown) {
        fclose(f);
        return fail("out of memory reading", path);
      }
      rec->events = grown;
      capacity *= 2;
    }
    rec->events[rec->count++] = (gf_event){x, y, p, t};
  }
  fclose(f);
  return 0;
}

static int configure(const options *o, gf_config *cfg) {
  if (gf_config_init(cfg, GF_NETWORK_NEST, GF_PROFILE_PAPER) != GF_OK) return fail("default configuration refused", NULL);
  /* network and profile first: they choose the defaults the other settings refine */
  for (int pass = 0; pass < 2; pass++) {
    for (int i = 0; i < o->n_sets; i++) {
      char name[128];
      const char *eq = strchr(o->sets[i], '=');
      if (!eq || eq == o->sets[i] || (size_t)(eq - o->sets[i]) >= sizeof name) return fail("--set needs NAME=VALUE", o->sets[i]);
      memcpy(name, o->sets[i], (size_t)(eq - o->sets[i]));
      name[eq - o->sets[i]] = '\0';
      double value = atof(eq + 1);
      int selector = !strcmp(name, "network") || !strcmp(name, "profile");
      if (pass == 0 && selector) {
        gf_network network = !strcmp(name, "network") ? (gf_network)(int)value : cfg->network;
        gf_profile profile = !strcmp(name, "profile") ? (gf_profile)(int)value : cfg->profile;
        if (gf_config_init(cfg, network, profile) != GF_OK) return fail("network/profile refused", o->sets[i]);
      } else if (pass == 1 && !selector) {
        char msg[GF_MSG_LEN] = "";
        if (!strcmp(name, "input_mode")) cfg->input_mode = (gf_input_mode)(int)value;
        else if (!strcmp(name, "seed")) cfg->seed = strtoull(eq + 1, NULL, 10);
        else if (gf_config_set(cfg, name, value, msg, sizeof msg) != GF_OK) return fail("--set refused", msg);
      }
    }
  }
  char msg[GF_MSG_LEN] = "";
  if (gf_config_validate(cfg, msg, sizeof msg) != GF_OK) return fail("configuration refused", msg);
  return 0;
}

static void write_header(FILE *f) {
  fputs("\"time\",\"forward_velocity\",\"yaw_rate\",\"turning\",\"winner\",\"ofi_rate\"", f);
  for (int p = 0; p < POPULATIONS; p++) fprintf(f, ",\"spikes.%s\"", population_names[p]);
  fputc('\n', f);
}

static void write_row(FILE *f, const gf_model *model, const gf_data *data, int64_t t_us, const int *map,
                      uint32_t *counts, int advanced) {
  gf_outputs out;
  gf_get_outputs(model, data, &out);
  if (advanced) gf_spike_counts(model, data, counts);
  fprintf(f, "%.17g,%.17g,%.17g,%d,%" PRId32 ",%.17g", (double)t_us * 1e-6, out.forward_velocity, out.yaw_rate,
          (int)out.turning, out.winner, out.ofi_rate_hz);
  for (int p = 0; p < POPULATIONS; p++) fprintf(f, ",%" PRIu32, (advanced && map[p] >= 0) ? counts[map[p]] : 0u);
  fputc('\n', f);
}

/* One pass over the recording; writes rows to `f` when it is not NULL. Returns 0 on success. */
static int replay(const options *o, const gf_model *model, gf_data *data, const recording *rec, FILE *f) {
  int map[GF_FMU_MAX_POPULATIONS];
  int n = gf_population_count(model);
  uint32_t *counts = calloc(n > 0 ? (size_t)n : 1, sizeof *counts);
  if (!counts) return fail("out of memory", NULL);
  for (int p = 0; p < POPULATIONS; p++) {
    map[p] = -1;
    for (int c = 0; c < n; c++)
      if (!strcmp(population_names[p], gf_population_name(model, c))) map[p] = c;
  }
  if (f) write_row(f, model, data, 0, map, counts, 0);
  size_t next = 0;
  int status = 0;
  for (int64_t t0 = 0; t0 < o->stop_us && !status; t0 += o->step_us) {
    int64_t t1 = t0 + o->step_us;
    size_t first = next;
    while (next < rec->count && rec->events[next].t_us < t1) next++;
    char msg[GF_MSG_LEN] = "";
    if (gf_push_events(model, data, rec->events + first, next - first, msg, sizeof msg) != GF_OK)
      status = fail("events refused", msg);
    else if (gf_advance(model, data, t1) != GF_OK)
      status = fail("advance refused", NULL);
    else if (f)
      write_row(f, model, data, t1, map, counts, 1);
  }
  free(counts);
  return status;
}

/* The network of the options, model and data; nonzero (with a message) when refused. */
static int open_network(const options *o, gf_model **model, gf_data **data) {
  gf_config cfg;
  if (configure(o, &cfg)) return 1;
  char msg[GF_MSG_LEN] = "";
  if (gf_model_create(&cfg, model, msg, sizeof msg) != GF_OK) return fail("model refused", msg);
  if (gf_data_create(*model, data) != GF_OK) {
    gf_model_free(*model);
    return fail("out of memory", NULL);
  }
  return 0;
}

static int command_run(const options *o, const recording *rec, const char *out) {
  gf_model *model = NULL;
  gf_data *data = NULL;
  if (open_network(o, &model, &data)) return 1;
  char tmp[4096];
  snprintf(tmp, sizeof tmp, "%s.tmp", out);
  FILE *f = fopen(tmp, "w");
  int status = f ? 0 : fail("cannot write", tmp);
  if (!status) {
    write_header(f);
    status = replay(o, model, data, rec, f);
    if (fclose(f) != 0) status = fail("write failed", tmp);
    if (!status && rename(tmp, out) != 0) status = fail("cannot rename to", out);
    if (status) remove(tmp);
  }
  gf_data_free(data);
  gf_model_free(model);
  return status;
}

static int command_bench(const options *o, const recording *rec) {
  gf_model *model = NULL;
  gf_data *data = NULL;
  if (open_network(o, &model, &data)) return 1;
  double best = 1e300;
  int status = 0;
  for (int r = 0; r < o->repeat && !status; r++) {
    gf_reset(model, data);
    struct timespec a, b;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &a);
    status = replay(o, model, data, rec, NULL);
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &b);
    double us = ((double)(b.tv_sec - a.tv_sec) * 1e6 + (double)(b.tv_nsec - a.tv_nsec) * 1e-3);
    if (us < best) best = us;
  }
  if (!status) {
    long long steps = (o->stop_us + o->step_us - 1) / o->step_us;
    printf("steps: %lld\nevents: %zu\nstep_us: %.3f\n", steps, rec->count, best / (double)steps);
  }
  gf_data_free(data);
  gf_model_free(model);
  return status;
}

/* One row per communication point t0 with the events of [t0, t0 + step); a last row at the stop time. */
static int command_input(const options *o, int version, const recording *rec, const char *out) {
  const int capacity = version == 2 ? GF_FMU_FMI2_CAPACITY : GF_FMU_CAPACITY_DEFAULT;
  static const char *const fields[4] = {"events.x", "events.y", "events.polarity", "events.t_us"};
  char tmp[4096];
  snprintf(tmp, sizeof tmp, "%s.tmp", out);
  FILE *f = fopen(tmp, "w");
  if (!f) return fail("cannot write", tmp);
  fputs("\"time\",\"events.count\"", f);
  for (int k = 0; k < 4; k++) {
    if (version == 3) fprintf(f, ",\"%s\"", fields[k]);
    else
      for (int e = 1; e <= capacity; e++) fprintf(f, ",\"%s[%d]\"", fields[k], e);
  }
  fputc('\n', f);
  size_t next = 0;
  int status = 0;
  for (int64_t t0 = 0; t0 <= o->stop_us && !status; t0 += o->step_us) {
    int64_t t1 = t0 < o->stop_us ? t0 + o->step_us : t0; /* the row at the stop time holds no events */
    size_t first = next;
    while (next < rec->count && rec->events[next].t_us < t1) next++;
    size_t n = next - first;
    if (n > (size_t)capacity) {
      fprintf(stderr, "gf_fmu_replay: %zu events in the step at t = %lld us exceed the FMU's %d inputs\n", n,
              (long long)t0, capacity);
      status = 1;
      break;
    }
    fprintf(f, "%.17g,%zu", (double)t0 * 1e-6, n);
    for (int k = 0; k < 4; k++) {
      fputc(',', f);
      for (int e = 0; e < capacity; e++) {
        int32_t v = 0;
        if ((size_t)e < n) {
          const gf_event *ev = &rec->events[first + (size_t)e];
          v = k == 0 ? ev->x : k == 1 ? ev->y : k == 2 ? ev->polarity : (int32_t)(ev->t_us - t0);
        }
        fprintf(f, e == 0 ? "%" PRId32 : (version == 3 ? " %" PRId32 : ",%" PRId32), v);
      }
    }
    fputc('\n', f);
  }
  if (fclose(f) != 0 && !status) status = fail("write failed", tmp);
  if (!status && rename(tmp, out) != 0) status = fail("cannot rename to", out);
  if (status) remove(tmp);
  return status;
}

int main(int argc, char **argv) {
  options o = {5000, 2000000, 3, 0, {0}};
  const char *positional[4];
  int n_positional = 0;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--step-us") && i + 1 < argc) o.step_us = atoll(argv[++i]);
    else if (!strcmp(argv[i], "--stop-us") && i + 1 < argc) o.stop_us = atoll(argv[++i]);
    else if (!strcmp(argv[i], "--repeat") && i + 1 < argc) o.repeat = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--set") && i + 1 < argc && o.n_sets < MAX_SETS) o.sets[o.n_sets++] = argv[++i];
    else if (argv[i][0] == '-') return fail("unknown option", argv[i]);
    else if (n_positional < 4) positional[n_positional++] = argv[i];
    else return fail("too many arguments", argv[i]);
  }
  if (o.step_us <= 0 || o.step_us % GF_STEP_US != 0) return fail("--step-us must be a positive multiple of 100", NULL);
  if (o.stop_us <= 0 || o.repeat <= 0) return fail("--stop-us and --repeat must be positive", NULL);
  if (n_positional < 2) {
    fprintf(stderr, "usage: gf_fmu_replay run EVENTS.csv OUT.csv | input 2|3 EVENTS.csv IN.csv | bench EVENTS.csv "
                    "[--step-us N] [--stop-us N] [--repeat N] [--set NAME=VALUE]...\n");
    return 2;
  }
  const char *command = positional[0];
  recording rec = {NULL, 0};
  int status;
  if (!strcmp(command, "run") && n_positional == 3)
    status = read_recording(positional[1], &rec) || command_run(&o, &rec, positional[2]);
  else if (!strcmp(command, "bench") && n_positional == 2)
    status = read_recording(positional[1], &rec) || command_bench(&o, &rec);
  else if (!strcmp(command, "input") && n_positional == 4 &&
           (!strcmp(positional[1], "2") || !strcmp(positional[1], "3")))
    status = read_recording(positional[2], &rec) || command_input(&o, atoi(positional[1]), &rec, positional[3]);
  else
    status = fail("unknown command or wrong arguments", command);
  free(rec.events);
  return status;
}
