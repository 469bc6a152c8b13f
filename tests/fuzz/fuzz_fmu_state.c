/* fuzz_fmu_state -- libFuzzer target: serialized FMU state bytes given to fmi3DeserializeFMUState and
 * fmi2DeSerializeFMUstate, then set into the instance.
 *
 * One instance per FMI version lives for the whole run, initialised and stepped with events so that its state
 * has content; its serialized state is the baseline image. Byte 0 of an input chooses the version (bit 0: 0 for
 * 3.0, 1 for 2.0) and how the rest makes the bytes (bit 1):
 *   0: the rest is the serialized state as it is (any string: headers, truncated or foreign images);
 *   1: patches over the baseline image: byte 1 with low nibble 0 resizes the image first (int16 change of its
 *      length, new bytes 0), then (u32 offset, u8 length, bytes) write anywhere in it. Full-size images that
 *      differ from a real one in any place, without libFuzzer mutating 0.7 MB inputs.
 * The bytes are deserialized into a state object kept for the run and set into the instance. An accepted state is
 * stepped once with events (a state that parses but breaks the network's invariants shows up there), then the
 * baseline is set again. After each input the instance's state serializes to the baseline image, byte for byte:
 * a refused state (by deserialize or set) left it as it was, an accepted one was replaced by the baseline exactly.
 * With GF_FUZZ_SEED_DIR set, the initialisation writes seeds there: both baseline images as they are, and patch
 * programs (none, header, event queue, core, shorter, longer). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2Functions.h"
#include "fmi3Functions.h"
#include "gf_fuzz_fmu.h"

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
  (void)env, (void)status;
  gf_fuzz_check_message(category, message);
}
static void logger2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                    fmi2String message, ...) {
  (void)env, (void)name, (void)status;
  char text[1024];
  va_list args;
  va_start(args, message);
  vsnprintf(text, sizeof text, message, args);
  va_end(args);
  gf_fuzz_check_message(category, text);
}
static fmi2CallbackFunctions callbacks2 = {logger2, NULL, NULL, NULL, NULL};

static fmi3Instance fmu3;
static fmi2Component fmu2;
static fmi3FMUState base3, given3, now3; /* baseline, the deserialized input, the instance after a refusal */
static fmi2FMUstate base2, given2, now2;
static uint8_t *image[2]; /* baseline images: [0] FMI 3.0, [1] FMI 2.0 */
static size_t image_size[2];
static uint8_t *scratch; /* as long as the longer image */
extern int gf_fuzz_baseline_walks; /* the baseline's walks without comparison tracing (gf_fuzz_data_untraced.c) */

/* A few events into each step: FMI 3.0 arrays, FMI 2.0 scalars (vr 10000 + field * 1000 + element). */
enum { EVENTS = 40 };
static void events3(int step) {
  fmi3Int32 v[4][EVENTS], count = EVENTS;
  for (int i = 0; i < EVENTS; i++)
    v[0][i] = (step * 13 + i * 7) % 128, v[1][i] = (i * 5) % 40, v[2][i] = i & 1, v[3][i] = (i * 97) % 5000;
  fmi3ValueReference vr_count = 2;
  fmi3SetInt32(fmu3, &vr_count, 1, &count, 1);
  for (fmi3ValueReference vr = 3; vr <= 6; vr++) {
    fmi3Int32 full[GF_FMU_CAPACITY_DEFAULT] = {0};
    memcpy(full, v[vr - 3], sizeof v[0]);
    fmi3SetInt32(fmu3, &vr, 1, full, GF_FMU_CAPACITY_DEFAULT);
  }
}
static void events2(int step) {
  fmi2ValueReference vr[EVENTS];
  fmi2Integer v[EVENTS], count = EVENTS;
  fmi2ValueReference vr_count = 2;
  fmi2SetInteger(fmu2, &vr_count, 1, &count);
  for (int f = 0; f < 4; f++) {
    for (int i = 0; i < EVENTS; i++) {
      vr[i] = GF_FMU_VR_FMI2_EVENTS + (unsigned)f * GF_FMU_FMI2_CAPACITY + (unsigned)i;
      v[i] = f == 0 ? (step * 13 + i * 7) % 128 : f == 1 ? (i * 5) % 40 : f == 2 ? i & 1 : (i * 97) % 5000;
    }
    fmi2SetInteger(fmu2, vr, EVENTS, v);
  }
}

static double time3(void) {
  fmi3ValueReference vr = 0;
  fmi3Float64 t = -1;
  fmi3GetFloat64(fmu3, &vr, 1, &t, 1);
  return t;
}
static double time2(void) {
  fmi2Real t = -1;
  fmi2GetRealStatus(fmu2, fmi2LastSuccessfulTime, &t);
  return t;
}
static void steps3(int n) {
  fmi3Boolean a, b, c;
  fmi3Float64 last;
  for (int k = 0; k < n; k++) {
    events3(k);
    if (fmi3DoStep(fmu3, time3(), 0.005, fmi3False, &a, &b, &c, &last) != fmi3OK) break;
  }
}
static void steps2(int n) {
  for (int k = 0; k < n; k++) {
    events2(k);
    if (fmi2DoStep(fmu2, time2(), 0.005, fmi2True) != fmi2OK) break;
  }
}

static void write_seed(const char *dir, const char *name, uint8_t selector, const uint8_t *bytes, size_t n) {
  char path[4096];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  FILE *f = fopen(path, "wb");
  if (!f) abort();
  fwrite(&selector, 1, 1, f);
  fwrite(bytes, 1, n, f);
  fclose(f);
}

/* Patch programs over the baseline (selector bit 1), little-endian as gf_fuzz_input.h reads them. */
static void write_patch_seeds(const char *dir, int v) {
  const uint8_t sel = (uint8_t)(2 | v);
  const char *const version = v ? "fmi2" : "fmi3";
  const uint32_t core = (uint32_t)image_size[v] / 2, tail = (uint32_t)image_size[v] - 40;
  const struct {
    const char *name;
    uint8_t bytes[16];
    size_t n;
  } programs[] = {
      {"baseline", {1}, 1},                                                              /* no patch */
      {"magic", {1, 0, 0, 0, 0, 2, 'G', 'X'}, 8},                                         /* wrapper magic */
      {"count", {1, 40, 0, 0, 0, 4, 0xff, 0xff, 0, 0}, 10},                               /* events.count */
      {"core", {1, (uint8_t)core, (uint8_t)(core >> 8), (uint8_t)(core >> 16), 0, 8, 0xff, 0xff, 0xff, 0xff,
                0xff, 0xff, 0xff, 0x7f}, 14},                                              /* a core value */
      {"tail", {1, (uint8_t)tail, (uint8_t)(tail >> 8), (uint8_t)(tail >> 16), 0, 4, 0xff, 0xff, 0xff, 0xff}, 10},
      {"shorter", {0, 0xff, 0xff}, 3},                                                     /* one byte less */
      {"longer", {0, 1, 0}, 3},                                                            /* one byte more */
  };
  for (size_t k = 0; k < sizeof programs / sizeof programs[0]; k++) {
    char name[64];
    snprintf(name, sizeof name, "patch_%s_%s", version, programs[k].name);
    write_seed(dir, name, sel, programs[k].bytes, programs[k].n);
  }
}

/* The instance's state now, serialized, equals its baseline image. */
static int unchanged(int v) {
  size_t n = 0;
  int ok = v == 0 ? fmi3GetFMUState(fmu3, &now3) == fmi3OK && fmi3SerializedFMUStateSize(fmu3, now3, &n) == fmi3OK &&
                        n == image_size[0] && fmi3SerializeFMUState(fmu3, now3, scratch, n) == fmi3OK
                  : fmi2GetFMUstate(fmu2, &now2) == fmi2OK && fmi2SerializedFMUstateSize(fmu2, now2, &n) == fmi2OK &&
                        n == image_size[1] && fmi2SerializeFMUstate(fmu2, now2, (fmi2Byte *)scratch, n) == fmi2OK;
  return ok && memcmp(scratch, image[v], n) == 0;
}

int LLVMFuzzerInitialize(int *argc, char ***argv) {
  (void)argc, (void)argv;
  char token[GF_FMU_TOKEN_LEN];
  gf_fuzz_token(3, token);
  fmu3 = fmi3InstantiateCoSimulation("fuzz3", token, NULL, fmi3False, fmi3True, fmi3False, fmi3False, NULL, 0, NULL,
                                     logger3, NULL);
  gf_fuzz_token(2, token);
  fmu2 = fmi2Instantiate("fuzz2", fmi2CoSimulation, token, NULL, &callbacks2, fmi2False, fmi2True);
  if (!fmu3 || !fmu2) abort();
  if (fmi3EnterInitializationMode(fmu3, fmi3False, 0, 0.0, fmi3False, 0) != fmi3OK ||
      fmi3ExitInitializationMode(fmu3) != fmi3OK || fmi2SetupExperiment(fmu2, fmi2False, 0, 0.0, fmi2False, 0) ||
      fmi2EnterInitializationMode(fmu2) || fmi2ExitInitializationMode(fmu2))
    abort();
  steps3(4);
  steps2(4);
  events3(9); /* pending inputs are part of the state */
  events2(9);
  if (fmi3GetFMUState(fmu3, &base3) != fmi3OK || fmi2GetFMUstate(fmu2, &base2) != fmi2OK) abort();
  if (fmi3SerializedFMUStateSize(fmu3, base3, &image_size[0]) != fmi3OK ||
      fmi2SerializedFMUstateSize(fmu2, base2, &image_size[1]) != fmi2OK)
    abort();
  for (int v = 0; v < 2; v++) image[v] = gf_fuzz_alloc(image_size[v], 1);
  scratch = gf_fuzz_alloc(image_size[0] > image_size[1] ? image_size[0] : image_size[1], 1);
  if (fmi3SerializeFMUState(fmu3, base3, image[0], image_size[0]) != fmi3OK ||
      fmi2SerializeFMUstate(fmu2, base2, (fmi2Byte *)image[1], image_size[1]) != fmi2OK)
    abort();
  const char *dir = getenv("GF_FUZZ_SEED_DIR");
  if (dir) {
    write_seed(dir, "state_fmi3", 0, image[0], image_size[0]);
    write_seed(dir, "state_fmi2", 1, image[1], image_size[1]);
    write_patch_seeds(dir, 0);
    write_patch_seeds(dir, 1);
  }
  return 0;
}

/* The bytes of an input: as given, or the baseline image resized and patched. Exactly as long as the image is
 * (AddressSanitizer guards its end); *n is its length. */
static uint8_t *state_bytes(int v, const uint8_t *data, size_t size, size_t *n) {
  gf_fuzz_input in = {data, size, 1};
  if (!(data[0] & 2)) {
    *n = size - 1;
    uint8_t *bytes = gf_fuzz_alloc(*n, 1);
    memcpy(bytes, data + 1, *n);
    return bytes;
  }
  long length = (long)image_size[v];
  if ((gf_fuzz_u8(&in) & 0x0f) == 0) length += (int16_t)gf_fuzz_u16(&in);
  *n = length > 0 ? (size_t)length : 0;
  uint8_t *bytes = gf_fuzz_alloc(*n, 1);
  memcpy(bytes, image[v], *n < image_size[v] ? *n : image_size[v]);
  while (gf_fuzz_more(&in) && *n) {
    size_t at = gf_fuzz_u32(&in) % *n, len = gf_fuzz_u8(&in);
    for (size_t k = 0; k < len && gf_fuzz_more(&in); k++) {
      uint8_t b = gf_fuzz_u8(&in);
      if (at + k < *n) bytes[at + k] = b;
    }
  }
  return bytes;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 1) return 0;
  const int v = data[0] & 1;
  size_t n;
  uint8_t *bytes = state_bytes(v, data, size, &n);
  int accepted;
  if (v == 0) {
    accepted = fmi3DeserializeFMUState(fmu3, bytes, n, &given3) == fmi3OK && fmi3SetFMUState(fmu3, given3) == fmi3OK;
    if (accepted) {
      steps3(1);
      gf_fuzz_baseline_walks = 1;
      if (fmi3SetFMUState(fmu3, base3) != fmi3OK) abort();
    }
  } else {
    accepted = fmi2DeSerializeFMUstate(fmu2, (const fmi2Byte *)bytes, n, &given2) == fmi2OK &&
               fmi2SetFMUstate(fmu2, given2) == fmi2OK;
    if (accepted) {
      steps2(1);
      gf_fuzz_baseline_walks = 1;
      if (fmi2SetFMUstate(fmu2, base2) != fmi2OK) abort();
    }
  }
  /* A refused state left the instance as it was; after an accepted one (and a step), setting the baseline again
   * restored it bit for bit. */
  gf_fuzz_baseline_walks = 1;
  if (!unchanged(v)) abort();
  gf_fuzz_baseline_walks = 0;
  free(bytes);
  return 0;
}
