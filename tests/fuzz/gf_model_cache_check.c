/* gf_model_cache_check -- the model cache of the fuzz targets (gf_fuzz_model_cache.c) keeps what the sanitizers
 * see: the same configuration gets the cached model, another one a new model, and a model used after its
 * gf_model_free is reported by AddressSanitizer as on a freed model. Prints one line per check, then makes that
 * use on purpose: the run must end in an ASan report (tests/test_hardening_fuzz.py). With the argument "exit" it
 * ends normally instead: LeakSanitizer must find no leak in the models the cache still holds. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gapfinder/snn.h"

static gf_model *create(const gf_config *cfg) {
  gf_model *m = NULL;
  char msg[GF_MSG_LEN] = "";
  if (gf_model_create(cfg, &m, msg, sizeof msg) != GF_OK) {
    printf("FAIL: model: %s\n", msg);
    exit(1);
  }
  return m;
}

int main(int argc, char **argv) {
  gf_config cfg, other;
  char msg[GF_MSG_LEN];
  gf_config_init(&cfg, GF_NETWORK_NEST, GF_PROFILE_PAPER);
  other = cfg;
  if (gf_config_set(&other, "poisson_rate", 50, msg, sizeof msg) != GF_OK) return 1;
  gf_model *a = create(&cfg);
  gf_model_free(a);
  gf_model *b = create(&cfg), *c = create(&other);
  printf("%s same configuration: the cached model\n", a == b ? "PASS" : "FAIL");
  printf("%s other configuration: a model of its own\n", c != b ? "PASS" : "FAIL");
  printf("%s neurons %d\n", gf_neuron_count(b) == gf_neuron_count(c) && gf_neuron_count(b) > 0 ? "PASS" : "FAIL",
         gf_neuron_count(b));
  gf_model_free(c);
  gf_model_free(b);
  if (argc > 1 && !strcmp(argv[1], "exit")) return 0;
  printf("using the freed model now\n");
  fflush(stdout);
  return gf_neuron_count(b) > 0 ? 0 : 3; /* AddressSanitizer stops here */
}
