/* The parameter table and the configuration functions (defaults, set, get, validate). */
#include "gf_internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

typedef struct gf_param_row {
  gf_param_info info;
  double def_paper, def_authors;
} gf_param_row;

static const gf_param_row table[GF_PARAM_COUNT] = {
#define GF_X_ROW(ID, name, unit, lo, hi, integer, dp, da, desc) {{name, unit, lo, hi, integer, desc}, dp, da},
    GF_PARAM_TABLE(GF_X_ROW)
#undef GF_X_ROW
};

_Static_assert(GF_PARAM_COUNT <= GF_MAX_PARAMS, "parameter table exceeds GF_MAX_PARAMS");

int gf_param_count(void) { return GF_PARAM_COUNT; }

const gf_param_info *gf_param(int index) {
  return (index >= 0 && index < GF_PARAM_COUNT) ? &table[index].info : NULL;
}

int gf_param_index(const char *name) {
  if (!name) return -1;
  for (int i = 0; i < GF_PARAM_COUNT; ++i)
    if (strcmp(table[i].info.name, name) == 0) return i;
  return -1;
}

static void message(char *msg, size_t msg_len, const char *fmt, const char *name, double value) {
  if (msg && msg_len > 0) snprintf(msg, msg_len, fmt, name, value);
}

/* The SpiNNaker robot network (spec 5): SPTC and sEMD parameters of its table, weights x1000 pA,
 * 1 ms delays into and out of the SPTC; everything downstream keeps the NEST values (OQ-18). */
static void spinnaker_overrides(double *v) {
  const int blocks[2] = {P_SPTC_E_L, P_TDE_E_L};
  for (int b = 0; b < 2; ++b) {
    double *p = v + blocks[b];
    p[GF_NP_E_L] = -60;
    p[GF_NP_C_M] = 250;
    p[GF_NP_TAU_M] = 20;
    p[GF_NP_T_REF] = 1;
    p[GF_NP_TAU_EX] = 20;
    p[GF_NP_TAU_IN] = 20;
    p[GF_NP_V_TH] = -50;
    p[GF_NP_V_RESET] = -85;
    p[GF_NP_V_M] = -60;
  }
  v[P_W_DVS_SPTC] = 200;
  v[P_DVS_DELAY] = 1;
  v[P_W_TDE_O2O] = 200;
  v[P_W_TDE_NB] = 200;
  v[P_SPTC_TDE_DELAY] = 1;
  v[P_TDE_GAIN_RESET] = 10;
}

gf_status gf_config_init(gf_config *cfg, gf_network network, gf_profile profile) {
  if (!cfg) return GF_ERR_ARG;
  if (network != GF_NETWORK_NEST && network != GF_NETWORK_SPINNAKER) return GF_ERR_PARAM;
  if (profile != GF_PROFILE_PAPER && profile != GF_PROFILE_AUTHORS) return GF_ERR_PARAM;
  memset(cfg, 0, sizeof *cfg);
  cfg->network = network;
  cfg->profile = profile;
  cfg->input_mode = GF_INPUT_EVENTS;
  cfg->seed = 1;
  for (int i = 0; i < GF_PARAM_COUNT; ++i)
    cfg->value[i] = profile == GF_PROFILE_AUTHORS ? table[i].def_authors : table[i].def_paper;
  if (network == GF_NETWORK_SPINNAKER) spinnaker_overrides(cfg->value);
  return GF_OK;
}

static gf_status check_value(int i, double value, char *msg, size_t msg_len) {
  const gf_param_info *p = &table[i].info;
  if (!isfinite(value) || value < p->min || value > p->max) {
    if (msg && msg_len > 0)
      snprintf(msg, msg_len, "%s must be in [%.15g, %.15g]%s%s (got %.15g)", p->name, p->min, p->max,
               strcmp(p->unit, "1") ? " " : "", strcmp(p->unit, "1") ? p->unit : "", value); /* "1": no unit */
    return GF_ERR_PARAM;
  }
  if (p->is_integer && value != floor(value)) {
    message(msg, msg_len, "%s must be an integer (got %.15g)", p->name, value);
    return GF_ERR_PARAM;
  }
  return GF_OK;
}

gf_status gf_config_set(gf_config *cfg, const char *name, double value, char *msg, size_t msg_len) {
  if (!cfg || !name) return GF_ERR_ARG;
  const int i = gf_param_index(name);
  if (i < 0) {
    if (msg && msg_len > 0) snprintf(msg, msg_len, "unknown parameter \"%s\"", name);
    return GF_ERR_PARAM;
  }
  const gf_status st = check_value(i, value, msg, msg_len);
  if (st == GF_OK) cfg->value[i] = value;
  return st;
}

gf_status gf_config_get(const gf_config *cfg, const char *name, double *value) {
  if (!cfg || !name || !value) return GF_ERR_ARG;
  const int i = gf_param_index(name);
  if (i < 0) return GF_ERR_PARAM;
  *value = cfg->value[i];
  return GF_OK;
}

/* A duration must be a positive whole number of 0.1 ms steps (to 1e-9 relative). */
static int on_grid(double ms) {
  const double steps = ms / (GF_STEP_US * 1e-3);
  return fabs(steps - round(steps)) <= 1e-9 * fmax(1.0, steps);
}

gf_status gf_config_validate(const gf_config *cfg, char *msg, size_t msg_len) {
  if (!cfg) return GF_ERR_ARG;
  if (cfg->network != GF_NETWORK_NEST && cfg->network != GF_NETWORK_SPINNAKER) {
    message(msg, msg_len, "%s must be 0 (nest) or 1 (spinnaker) (got %g)", "network", (double)cfg->network);
    return GF_ERR_PARAM;
  }
  if (cfg->profile != GF_PROFILE_PAPER && cfg->profile != GF_PROFILE_AUTHORS) {
    message(msg, msg_len, "%s must be 0 (paper) or 1 (authors) (got %g)", "profile", (double)cfg->profile);
    return GF_ERR_PARAM;
  }
  if (cfg->input_mode != GF_INPUT_EVENTS && cfg->input_mode != GF_INPUT_DC) {
    message(msg, msg_len, "%s must be 0 (events) or 1 (dc) (got %g)", "input_mode", (double)cfg->input_mode);
    return GF_ERR_PARAM;
  }
  const double *v = cfg->value;
  for (int i = 0; i < GF_PARAM_COUNT; ++i) {
    const gf_status st = check_value(i, v[i], msg, msg_len);
    if (st != GF_OK) return st;
  }
  static const int blocks[] = {P_SPTC_E_L, P_TDE_E_L, P_INT_E_L, P_WTA_E_L, P_MOT_E_L, P_GI_E_L, P_OFI_E_L, P_ET_E_L};
  for (size_t b = 0; b < sizeof blocks / sizeof blocks[0]; ++b) {
    const int o = blocks[b];
    if (v[o + GF_NP_V_RESET] >= v[o + GF_NP_V_TH]) {
      message(msg, msg_len, "%s must be below the threshold (got %g mV)", table[o + GF_NP_V_RESET].info.name,
              v[o + GF_NP_V_RESET]);
      return GF_ERR_PARAM;
    }
    if (!on_grid(v[o + GF_NP_T_REF])) {
      message(msg, msg_len, "%s must be a multiple of 0.1 ms (got %g ms)", table[o + GF_NP_T_REF].info.name,
              v[o + GF_NP_T_REF]);
      return GF_ERR_PARAM;
    }
  }
  static const int durations[] = {P_DVS_DELAY, P_SPTC_TDE_DELAY, P_MOT_CHAIN_DELAY, P_TURN_HOLD, P_DC_WINDOW};
  for (size_t d = 0; d < sizeof durations / sizeof durations[0]; ++d)
    if (!on_grid(v[durations[d]])) {
      message(msg, msg_len, "%s must be a multiple of 0.1 ms (got %g ms)", table[durations[d]].info.name,
              v[durations[d]]);
      return GF_ERR_PARAM;
    }
  if (v[P_RATE_TAU_SLOW] == v[P_RATE_TAU_FAST]) {
    message(msg, msg_len, "%s must differ from rate_tau_fast (got %g ms)", "rate_tau_slow", v[P_RATE_TAU_SLOW]);
    return GF_ERR_PARAM;
  }
  if (cfg->network == GF_NETWORK_NEST) {
    const double mot = v[P_MOT_SIZE];
    const double highest_chain = 2 * 31 + v[P_MOT_OFFSET];
    if (highest_chain >= mot) {
      message(msg, msg_len, "%s too large: WTA column 31 would excite MOT neuron %g", "mot_chain_offset",
              highest_chain);
      return GF_ERR_PARAM;
    }
    static const int targets[] = {P_MOT_SAT_TARGET, P_ET_MOT_TARGET};
    for (int t = 0; t < 2; ++t)
      if (v[targets[t]] >= mot) {
        message(msg, msg_len, "%s must be below mot_size (got %g)", table[targets[t]].info.name, v[targets[t]]);
        return GF_ERR_PARAM;
      }
  }
  return GF_OK;
}
