/* Deliberately broken and minimal estimator plugins for the loader tests, in plain C against
 * estimator_abi.h alone. One source, one library per -DVARIANT; -DPLUGIN_NAME is the <name>
 * of the library's file. Every variant marks, from a static initialiser, that its code ran:
 * SWARMLOC_TEST_PLUGIN_RAN=<name> in the environment. */
#define _POSIX_C_SOURCE 200112L /* setenv */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "swarmloc/estimator_abi.h"

struct swl_estimator {
  int calls;
  char error[128];
};

static char g_create_error[128] = "";

#if VARIANT == 6 /* badname: the file says test_badname */
#define REPORTED_NAME "someone_else"
#else
#define REPORTED_NAME PLUGIN_NAME
#endif

__attribute__((constructor)) static void mark_loaded(void) {
  setenv("SWARMLOC_TEST_PLUGIN_RAN", PLUGIN_NAME, 1);
}

static swl_estimator* create(const char* params_json) {
#if VARIANT == 3 /* failcreate */
  (void)params_json;
  strcpy(g_create_error, "param 'gain' is required");
  return NULL;
#else
  (void)params_json;
  g_create_error[0] = '\0';
  return (swl_estimator*)calloc(1, sizeof(swl_estimator));
#endif
}

/* Echo: known units come back as full poses, everything else unresolved. */
static int32_t solve(swl_estimator* e, const swl_problem* p, swl_solution* out) {
  e->calls++;
#if VARIANT == 4 /* badanswer */
  (void)p;
  out->units[0].resolution = 7;
  return 0;
#else
  uint32_t i;
  int k;
  if (p->unit_count == 0) {
    strcpy(e->error, "no units");
    return 1;
  }
  for (i = 0; i < p->unit_count; ++i) {
    if (!p->units[i].known) continue;
    out->units[i].resolution = SWL_FULL_POSE;
    for (k = 0; k < 3; ++k) out->units[i].pose[k] = p->units[i].pose[k];
    for (k = 0; k < 9; ++k) out->units[i].cov[k] = p->units[i].cov[k];
  }
#if VARIANT == 7 /* nonfinite: the first unit not known comes back at (100, 200, 0.5) on the \
                     first call, NaN on every later one (sigma 1e-300 did that) */
  for (i = 0; i < p->unit_count; ++i) {
    if (p->units[i].known) continue;
    out->units[i].resolution = SWL_FULL_POSE;
    out->units[i].pose[0] = e->calls == 1 ? 100.0 : NAN;
    out->units[i].pose[1] = 200.0;
    out->units[i].pose[2] = 0.5;
    for (k = 0; k < 9; ++k) out->units[i].cov[k] = k % 4 == 0 ? 1.0 : 0.0;
    break;
  }
#endif
  return 0;
#endif
}

static const char* last_error(const swl_estimator* e) {
  return e ? e->error : g_create_error;
}
static void destroy(swl_estimator* e) {
  free(e);
}

#if VARIANT == 2 /* badabi: built for a later ABI, in the info and in the table */
#define ABI_VERSION (SWARMLOC_ESTIMATOR_ABI_VERSION + 41u)
#else
#define ABI_VERSION SWARMLOC_ESTIMATOR_ABI_VERSION
#endif

#if VARIANT != 5 /* noinfo: an ABI version 1 plugin, the function table only */
SWARMLOC_ESTIMATOR_EXPORT const swl_estimator_info swarmloc_estimator_info = {
    ABI_VERSION, sizeof(swl_estimator_info), REPORTED_NAME};
#endif

#if VARIANT == 9 /* smoothing: smoothed() puts every unit not known at (t, calls) */
static int32_t smoothed(swl_estimator* e, double t, const swl_problem* p, swl_solution* out) {
  uint32_t i;
  for (i = 0; i < p->unit_count; ++i) {
    if (p->units[i].known) continue;
    out->units[i].resolution = SWL_POSITION_ONLY;
    out->units[i].pose[0] = t;
    out->units[i].pose[1] = e->calls;
  }
  return 0;
}
#define SMOOTHED smoothed
#else
#define SMOOTHED NULL
#endif

#if VARIANT == 8 /* oldtable: built before smoothed() was appended to the table */
#define TABLE_SIZE SWARMLOC_ESTIMATOR_API_BASE_SIZE
#elif VARIANT == 10 /* shorttable: a table cut inside its required fields */
#define TABLE_SIZE (SWARMLOC_ESTIMATOR_API_BASE_SIZE - 1)
#else
#define TABLE_SIZE sizeof(swl_estimator_api)
#endif

static const swl_estimator_api api = {ABI_VERSION,          TABLE_SIZE, REPORTED_NAME,
                                      "loader test plugin", create,     solve,
                                      last_error,           destroy,    SMOOTHED};

#if VARIANT != 1 /* nosym has no entry point */
__attribute__((visibility("default"))) const swl_estimator_api* swarmloc_estimator_api(void) {
  return &api;
}
#else
__attribute__((visibility("default"))) const swl_estimator_api* some_other_name(void) {
  return &api;
}
#endif
