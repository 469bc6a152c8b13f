/* gf_fuzz_model_cache.c -- the fuzz targets build each SNN model once per process, not once per input.
 *
 * Linked with -Wl,--wrap=gf_model_create,--wrap=gf_model_free: the calls of the code under test (the FMU
 * instance layer, the configuration target) come here. A gf_model is immutable after creation and may be shared
 * by many gf_data (gapfinder/snn.h), and gf_model_create is deterministic: a configuration equal bit for bit to a
 * cached one gets the cached model, anything else builds a new one through the real function (which validates
 * first, so every refusal still happens). Building the NEST network (4,227 neurons, 291k synapses) is most of the
 * cost of an FMU input otherwise.
 *
 * A cached model that nobody holds is poisoned for AddressSanitizer, so a use after gf_model_free is still
 * reported as it would be on a freed model. LeakSanitizer does not follow pointers in poisoned memory: the arrays
 * of a cached model (those gf_model_free frees) are marked as not leaked. */
#include <sanitizer/asan_interface.h>
#include <sanitizer/lsan_interface.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "gf_internal.h"

gf_status __real_gf_model_create(const gf_config *cfg, gf_model **model, char *msg, size_t msg_len);
void __real_gf_model_free(gf_model *model);
gf_status __wrap_gf_model_create(const gf_config *cfg, gf_model **model, char *msg, size_t msg_len);
void __wrap_gf_model_free(gf_model *model);

enum { SLOTS = 4 }; /* the FMU targets: the default model plus a few parameter variations */

typedef struct slot {
  gf_config cfg;
  gf_model *model;
  int holders;
  uint64_t last_use;
} slot;

static slot cache[SLOTS];
static uint64_t clock_ticks;

static int same_config(const gf_config *a, const gf_config *b) {
  return a->network == b->network && a->profile == b->profile && a->input_mode == b->input_mode &&
         a->seed == b->seed && memcmp(a->value, b->value, sizeof a->value) == 0;
}

static void hold(slot *s) {
  if (s->holders++ == 0) ASAN_UNPOISON_MEMORY_REGION(s->model, sizeof *s->model);
  s->last_use = ++clock_ticks;
}

gf_status __wrap_gf_model_create(const gf_config *cfg, gf_model **model, char *msg, size_t msg_len) {
  if (cfg && model) {
    for (int i = 0; i < SLOTS; i++) {
      if (cache[i].model && same_config(&cache[i].cfg, cfg)) {
        hold(&cache[i]);
        *model = cache[i].model;
        return GF_OK;
      }
    }
  }
  gf_status st = __real_gf_model_create(cfg, model, msg, msg_len);
  if (st != GF_OK) return st;
  slot *victim = NULL; /* an empty slot, else the least recently used one nobody holds */
  for (int i = 0; i < SLOTS; i++) {
    slot *s = &cache[i];
    if (s->holders == 0 && (!victim || !s->model || (victim->model && s->last_use < victim->last_use))) victim = s;
  }
  if (victim) {
    if (victim->model) {
      ASAN_UNPOISON_MEMORY_REGION(victim->model, sizeof *victim->model);
      __real_gf_model_free(victim->model);
    }
    gf_model *m = *model;
    const void *arrays[] = {m->row_start, m->syn_tgt, m->syn_w, m->pixel_target, m->pop_of, m->word_pop};
    for (size_t a = 0; a < sizeof arrays / sizeof arrays[0]; a++)
      if (arrays[a]) __lsan_ignore_object(arrays[a]);
    victim->cfg = *cfg;
    victim->model = m;
    victim->holders = 0;
    hold(victim);
  }
  return GF_OK;
}

void __wrap_gf_model_free(gf_model *model) {
  if (!model) return;
  for (int i = 0; i < SLOTS; i++) {
    if (cache[i].model == model) {
      if (cache[i].holders <= 0) abort(); /* freed twice */
      if (--cache[i].holders == 0) ASAN_POISON_MEMORY_REGION(model, sizeof *model);
      return;
    }
  }
  __real_gf_model_free(model); /* not cached: every slot was held */
}
