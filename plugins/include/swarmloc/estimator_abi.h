/* swarmloc estimator plugin ABI, version 2.
 *
 * A plugin is a shared library libswarmloc_estimator_<name>.so exporting two symbols:
 *   - swarmloc_estimator_info, a const swl_estimator_info (ABI version, its own size, the
 *     plugin's name). The loader reads it from the file, without loading the library, and
 *     checks all three before dlopen: a plugin of another ABI version, or one whose name is
 *     not the <name> of its file, never has any of its code run (not even static
 *     initialisers). Define it with SWARMLOC_ESTIMATOR_DEFINE_INFO("<name>").
 *   - swarmloc_estimator_api(), a C function returning a pointer to a static, versioned
 *     table of functions. It is the first plugin function called; the loader checks the
 *     table (version, size, name, no NULL function) before calling anything in it.
 * Version 1 plugins had the table only; they are refused for the missing info symbol.
 *
 * Nothing C++-specific crosses this boundary: plain structs, arrays and C strings. The
 * caller owns every array; the plugin writes its answer into caller-allocated output arrays
 * and never frees anything it did not allocate. Strings returned by the plugin (name,
 * last_error) stay valid until the next call on the same estimator (or, for name and
 * description, as long as the library is loaded).
 *
 * Units: lengths in millimetres, angles in radians, times in seconds.
 */
#ifndef SWARMLOC_ESTIMATOR_ABI_H
#define SWARMLOC_ESTIMATOR_ABI_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SWARMLOC_ESTIMATOR_ABI_VERSION 2u
#define SWARMLOC_ESTIMATOR_ENTRY_POINT "swarmloc_estimator_api"
#define SWARMLOC_ESTIMATOR_INFO_SYMBOL "swarmloc_estimator_info"
#define SWARMLOC_ESTIMATOR_NAME_MAX 64

/* Plain data only (no pointers): the loader reads these bytes from the ELF file, where a
 * pointer would still be an unapplied relocation. */
typedef struct swl_estimator_info {
  uint32_t abi_version; /* SWARMLOC_ESTIMATOR_ABI_VERSION; always the first field */
  uint32_t struct_size; /* sizeof(swl_estimator_info) as the plugin was built */
  char name[SWARMLOC_ESTIMATOR_NAME_MAX]; /* NUL-terminated; the <name> of the file name */
} swl_estimator_info;

#if defined(__GNUC__)
#define SWARMLOC_ESTIMATOR_EXPORT __attribute__((visibility("default")))
#else
#define SWARMLOC_ESTIMATOR_EXPORT
#endif

/* Defines the exported swarmloc_estimator_info, in C and in C++ (where a namespace-scope
 * const would otherwise have internal linkage). Use once, at file scope. */
#ifdef __cplusplus
#define SWARMLOC_ESTIMATOR_DEFINE_INFO(name_literal)                                        \
  extern "C" SWARMLOC_ESTIMATOR_EXPORT const swl_estimator_info swarmloc_estimator_info = { \
      SWARMLOC_ESTIMATOR_ABI_VERSION, sizeof(swl_estimator_info), name_literal}
#else
#define SWARMLOC_ESTIMATOR_DEFINE_INFO(name_literal)                             \
  SWARMLOC_ESTIMATOR_EXPORT const swl_estimator_info swarmloc_estimator_info = { \
      SWARMLOC_ESTIMATOR_ABI_VERSION, sizeof(swl_estimator_info), name_literal}
#endif

/* A unit (sensor) of the swarm. Known units have a pose (with covariance, row-major 3x3 over
 * x, y, phi; all zeros = exact); unknown units are to be estimated. */
typedef struct swl_unit {
  const char* id;
  int32_t known; /* 1 = pose given, 0 = to be estimated */
  double pose[3];
  double cov[9];
} swl_unit;

/* A standalone landmark (not carried by a unit), to be estimated. */
typedef struct swl_landmark {
  const char* id;
} swl_landmark;

/* One range-bearing measurement from a unit to a unit or a landmark. `from` indexes units;
 * `to` indexes the node list: 0..unit_count-1 are units, unit_count.. are landmarks.
 * rho is centre to centre (sensor model applied), theta the bearing in the measuring unit's
 * frame. Repeated measurements of one pair are independent samples. */
typedef struct swl_measurement {
  uint32_t from;
  uint32_t to;
  double rho;
  double theta;
  double sigma_rho;
  double sigma_theta;
  double t; /* measurement time, seconds (0 when the problem is static) */
} swl_measurement;

typedef struct swl_problem {
  uint32_t unit_count;
  const swl_unit* units;
  uint32_t landmark_count;
  const swl_landmark* landmarks;
  uint32_t measurement_count;
  const swl_measurement* measurements;
  double t; /* time the estimate is wanted for, seconds (trackers); 0 for static problems */
} swl_problem;

/* How much of a node the estimator resolved. */
typedef enum swl_resolution {
  SWL_UNRESOLVED = 0,    /* no path to a known unit */
  SWL_POSITION_ONLY = 1, /* x, y only (orientation unobservable); cov is 2x2 in cov[0,1,3,4] */
  SWL_FULL_POSE = 2      /* x, y, phi with 3x3 cov */
} swl_resolution;

typedef struct swl_unit_estimate {
  int32_t resolution; /* swl_resolution */
  double pose[3];
  double cov[9]; /* row-major 3x3; for SWL_POSITION_ONLY the phi row/column are zero */
} swl_unit_estimate;

typedef struct swl_landmark_estimate {
  int32_t resolution; /* SWL_UNRESOLVED or SWL_POSITION_ONLY */
  double position[2];
  double cov[4]; /* row-major 2x2 */
} swl_landmark_estimate;

/* Caller-allocated: units[unit_count], landmarks[landmark_count]. */
typedef struct swl_solution {
  swl_unit_estimate* units;
  swl_landmark_estimate* landmarks;
} swl_solution;

typedef struct swl_estimator swl_estimator; /* opaque, owned by the plugin */

typedef struct swl_estimator_api {
  uint32_t abi_version; /* SWARMLOC_ESTIMATOR_ABI_VERSION */
  uint32_t struct_size; /* sizeof(swl_estimator_api) as the plugin was built */
  const char* name;     /* the same as swarmloc_estimator_info.name */
  const char* description;
  /* params_json: a JSON object (may be "{}" or NULL). Returns NULL on failure; the reason is
   * then available from last_error(NULL). */
  swl_estimator* (*create)(const char* params_json);
  /* Returns 0 on success, non-zero on failure (reason from last_error(estimator)). A
   * stateful estimator (a tracker) may keep state between calls. */
  int32_t (*solve)(swl_estimator* estimator, const swl_problem* problem, swl_solution* out);
  /* The last error on this estimator, or of the last failed create() when NULL. Never NULL:
   * "" when there was none. */
  const char* (*last_error)(const swl_estimator* estimator);
  void (*destroy)(swl_estimator* estimator);
  /* Optional: NULL, or missing from a table whose struct_size ends before it (a plugin built
   * before it was added). The estimate at a past time t, from every measurement solve() has
   * taken in so far: a smoother's non-causal answer, for post-hoc analysis (`swarmloc replay`
   * scores it beside solve()'s). problem is the last one solved (its units and landmarks
   * index out, its measurements are not read); out as for solve(), a node the estimator no
   * longer holds at t (t before its window) SWL_UNRESOLVED; cov may be all zeros (not
   * computed). Returns 0 on success, non-zero on failure (reason from last_error). Must not
   * change what later solve() calls return. */
  int32_t (*smoothed)(swl_estimator* estimator, double t, const swl_problem* problem,
                      swl_solution* out);
} swl_estimator_api;

/* The size of a version-2 table without the optional fields after destroy: the smallest
 * table a loader accepts. */
#define SWARMLOC_ESTIMATOR_API_BASE_SIZE (offsetof(swl_estimator_api, smoothed))

typedef const swl_estimator_api* (*swl_estimator_entry_fn)(void);

#ifdef __cplusplus
}
#endif

#endif /* SWARMLOC_ESTIMATOR_ABI_H */
