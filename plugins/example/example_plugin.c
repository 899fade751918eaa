/* A third-party estimator plugin, as docs/plugins.md describes: plain C99, compiled against
 * the installed estimator_abi.h alone (no swarmloc library, no C++). It places every unknown
 * unit that a known unit measured at the first such measurement's end point (eq. 4.11), with
 * the covariance of eq. 4.18 for that one measurement, as a position only.
 * Params: {} or {"inflate": k} to multiply that covariance by k > 0. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "swarmloc/estimator_abi.h"

struct swl_estimator {
  double inflate;
  char error[160];
};

static char g_error[160];

static swl_estimator* example_create(const char* params) {
  swl_estimator* e;
  double k = 1.0;
  const char* p = params ? params : "{}";
  while (*p == ' ') ++p;
  if (strncmp(p, "{}", 2) != 0 && sscanf(p, "{\"inflate\":%lf}", &k) != 1) {
    snprintf(g_error, sizeof g_error, "params: expected {} or {\"inflate\": k}, got %s", p);
    return NULL;
  }
  if (!(k > 0.0)) {
    snprintf(g_error, sizeof g_error, "params.inflate: must be > 0");
    return NULL;
  }
  e = (swl_estimator*)calloc(1, sizeof *e);
  if (!e) {
    snprintf(g_error, sizeof g_error, "out of memory");
    return NULL;
  }
  e->inflate = k;
  g_error[0] = '\0';
  return e;
}

static int32_t example_solve(swl_estimator* e, const swl_problem* p, swl_solution* out) {
  uint32_t i;
  int k;
  e->error[0] = '\0';
  for (i = 0; i < p->unit_count; ++i) {
    if (!p->units[i].known) continue;
    out->units[i].resolution = SWL_FULL_POSE;
    for (k = 0; k < 3; ++k) out->units[i].pose[k] = p->units[i].pose[k];
    for (k = 0; k < 9; ++k) out->units[i].cov[k] = p->units[i].cov[k];
  }
  for (i = 0; i < p->measurement_count; ++i) {
    const swl_measurement* m = &p->measurements[i];
    const swl_unit* from = &p->units[m->from];
    swl_unit_estimate* to;
    double beta, c, s, vr, vt;
    if (m->to >= p->unit_count || !from->known || p->units[m->to].known) continue;
    to = &out->units[m->to];
    if (to->resolution != SWL_UNRESOLVED) continue; /* the first measurement wins */
    beta = from->pose[2] + m->theta;
    c = cos(beta);
    s = sin(beta);
    vr = m->sigma_rho * m->sigma_rho;
    vt = m->sigma_theta * m->sigma_theta * m->rho * m->rho;
    to->resolution = SWL_POSITION_ONLY;
    to->pose[0] = from->pose[0] + m->rho * c;
    to->pose[1] = from->pose[1] + m->rho * s;
    to->cov[0] = e->inflate * (c * c * vr + s * s * vt);
    to->cov[1] = to->cov[3] = e->inflate * (c * s * (vr - vt));
    to->cov[4] = e->inflate * (s * s * vr + c * c * vt);
  }
  return 0;
}

static const char* example_last_error(const swl_estimator* e) {
  return e ? e->error : g_error;
}
static void example_destroy(swl_estimator* e) {
  free(e);
}

/* Read by the loader from the file before it is loaded; the name is the file's <name>. */
SWARMLOC_ESTIMATOR_DEFINE_INFO("example");

static const swl_estimator_api example_api = {
    SWARMLOC_ESTIMATOR_ABI_VERSION,
    sizeof(swl_estimator_api),
    "example",
    "Third-party example: first measurement from a known unit, position only",
    example_create,
    example_solve,
    example_last_error,
    example_destroy,
    NULL /* smoothed: optional, this estimator keeps no past */};

SWARMLOC_ESTIMATOR_EXPORT const swl_estimator_api* swarmloc_estimator_api(void) {
  return &example_api;
}
