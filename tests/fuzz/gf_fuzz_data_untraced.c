/* gf_fuzz_data_untraced.c -- fuzz_fmu_state only: the SNN core's state image functions (controller_c/src/
 * gf_data.c) once more, under other names and compiled without comparison tracing, for the walks over the
 * baseline image (restoring it, and the check that the instance equals it after every input). Those walks see the
 * same values at every input: tracing them cost a third of the target's CPU time and told libFuzzer nothing. The
 * walks over the fuzzed image go through the traced gf_data.c as before. gf_fuzz_state_guard.c chooses the copy
 * (gf_fuzz_baseline_walks); AddressSanitizer, UBSan and edge coverage are the same in both. A new external
 * function of gf_data.c is a duplicate symbol at link time until it is renamed here too. */
#define gf_data_create gf_untraced_data_create
#define gf_data_free gf_untraced_data_free
#define gf_reset gf_untraced_reset
#define gf_state_size gf_untraced_state_size
#define gf_state_save gf_untraced_state_save
#define gf_state_load gf_untraced_state_load
#define gf_state_time_us gf_untraced_state_time_us
#include "gf_data.c"
