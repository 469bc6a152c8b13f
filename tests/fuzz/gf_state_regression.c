/* gf_state_regression -- regression of a fuzz_fmu_state finding, built with the fuzz targets (ASan + UBSan).
 *
 * gf_state_load checked the queued inputs of a state image in its dry pass with fields that had already failed
 * their range check: a negative camera-event target indexed the population table before the image was refused,
 * and an input time near INT64_MAX overflowed the step computation. This program saves the state of a network
 * with one queued camera event, rewrites that event's target (to -1 and to 2^31 - 1) and its time (INT64_MAX)
 * in the image, and requires gf_state_load to refuse each with GF_ERR_SIZE and a message, and to leave the
 * network as it was (the same state image as an untouched network, and the same outputs after stepping).
 * Prints "PASS ..." lines; exit 0 when all pass. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gapfinder/snn.h"

static int failures;

/* Offset of the queued event in the image: its time (8 bytes little-endian) is unique in the image. */
static size_t find_time(const uint8_t *image, size_t size, int64_t t_us) {
  uint8_t key[8];
  for (int b = 0; b < 8; b++) key[b] = (uint8_t)((uint64_t)t_us >> (8 * b));
  size_t found = 0, hits = 0;
  for (size_t i = 0; i + 8 <= size; i++)
    if (!memcmp(image + i, key, 8)) found = i, hits++;
  if (hits != 1) {
    printf("FAIL: the event time occurs %zu times in the image\n", hits);
    exit(1);
  }
  return found;
}

static void put_le(uint8_t *p, uint64_t v, int bytes) {
  for (int b = 0; b < bytes; b++) p[b] = (uint8_t)(v >> (8 * b));
}

int main(void) {
  gf_config cfg;
  gf_model *model = NULL;
  gf_data *data = NULL, *copy = NULL;
  char msg[GF_MSG_LEN];
  if (gf_config_init(&cfg, GF_NETWORK_NEST, GF_PROFILE_PAPER) || gf_model_create(&cfg, &model, msg, sizeof msg) ||
      gf_data_create(model, &data) || gf_data_create(model, &copy)) {
    printf("FAIL: model: %s\n", msg);
    return 1;
  }
  const int64_t t_us = 987654321; /* a time nothing else in the image has */
  gf_event ev = {.x = 5, .y = 7, .polarity = 1, .t_us = t_us};
  if (gf_push_events(model, data, &ev, 1, msg, sizeof msg) != GF_OK) {
    printf("FAIL: push: %s\n", msg);
    return 1;
  }
  size_t size = gf_state_size(model);
  uint8_t *image = malloc(size), *bad = malloc(size);
  if (!image || !bad || gf_state_save(model, data, image, size) != GF_OK) return 1;
  /* the queue is saved one field after the other, each as a section of event_capacity entries: t_us, weight
   * (8 bytes each), target, order, kind (4 bytes each); the event is entry 0 */
  const size_t at = find_time(image, size, t_us), target_at = 16 * gf_event_capacity(model);
  const struct {
    const char *what;
    size_t offset;
    uint64_t value;
    int bytes;
  } cases[] = {{"target -1", target_at, 0xffffffffu, 4}, {"target 2^31-1", target_at, 0x7fffffffu, 4},
               {"time INT64_MAX", 0, (uint64_t)INT64_MAX, 8}};
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
    memcpy(bad, image, size);
    put_le(bad + at + cases[c].offset, cases[c].value, cases[c].bytes);
    msg[0] = 0;
    gf_status st = gf_state_load(model, copy, bad, size, msg, sizeof msg);
    int ok = st == GF_ERR_SIZE && msg[0] != 0;
    printf("%s state image with queued event %s refused (status %d: %s)\n", ok ? "PASS" : "FAIL", cases[c].what,
           (int)st, msg);
    failures += !ok;
  }
  /* the refused loads left `copy` untouched: its state image is a fresh network's, it steps to the same outputs,
   * and the good image still loads */
  gf_data *fresh = NULL;
  gf_outputs a, b;
  uint8_t *fresh_image = malloc(size);
  if (!fresh_image || gf_data_create(model, &fresh) || gf_state_save(model, copy, bad, size) ||
      gf_state_save(model, fresh, fresh_image, size))
    return 1;
  int same = !memcmp(bad, fresh_image, size);
  if (gf_advance(model, copy, 20000) || gf_advance(model, fresh, 20000)) return 1;
  gf_get_outputs(model, copy, &a);
  gf_get_outputs(model, fresh, &b);
  same = same && !memcmp(&a, &b, sizeof a);
  printf("%s refused images leave the network unchanged\n", same ? "PASS" : "FAIL");
  failures += !same;
  int loads = gf_state_load(model, fresh, image, size, msg, sizeof msg) == GF_OK;
  printf("%s the untouched image loads\n", loads ? "PASS" : "FAIL");
  failures += !loads;
  gf_data_free(fresh), gf_data_free(copy), gf_data_free(data), gf_model_free(model);
  free(image), free(bad), free(fresh_image);
  return failures != 0;
}
