/*
 * The C side of the cross-language test (run by tests/c_abi.rs): builds the
 * bonded cube of tests/cube/mod.rs through shatter.h in a static arena (no
 * heap), drops it on the plate, runs the steps given as argv[1] and prints
 * the state hash, which the Rust test compares with the host's. It also
 * checks the error paths and prints the structs' layout for the header
 * check. Exit status 0: every check passed.
 *
 * cc -std=c11 -Wall -Wextra -Werror -ffp-contract=off -I include \
 *    tests/cube.c libshatter_capi.a -lm -lpthread -ldl -o cube
 */
#include "shatter.h"

#include <inttypes.h>
#include <math.h>
#include <stdalign.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define N 4
#define PARTICLES (N * N * N)
#define BEAMS (3 * N * N * (N - 1))
static const double EDGE = 5.0e-4;    /* lattice spacing = rest length [m] */
static const double RADIUS = 2.5e-4;  /* [m] */
static const double DENSITY = 3000.0; /* [kg/m^3] */
static const double GAP = 1.0e-6;     /* lowest spheres above the plate [m] */
static const double SPEED = 50.0;     /* impact speed [m/s] */

static alignas(64) unsigned char arena[1 << 20];

static int failures = 0;

#define CHECK(cond)                                                  \
  do {                                                               \
    if (!(cond)) {                                                   \
      fprintf(stderr, "cube.c:%d: check failed: %s\n", __LINE__, #cond); \
      failures++;                                                    \
    }                                                                \
  } while (0)

/* Fails the run with the status's message when a call does not return ok. */
#define OK(call)                                                                        \
  do {                                                                                  \
    ShatterStatus s_ = (call);                                                          \
    if (s_ != SHATTER_STATUS_OK) {                                                      \
      fprintf(stderr, "cube.c:%d: %s: %s\n", __LINE__, #call, shatter_status_message(s_)); \
      exit(1);                                                                          \
    }                                                                                   \
  } while (0)

#define SIZE(T) printf("size %s %zu\n", #T, sizeof(T))
#define OFFSET(T, f) printf("offset %s.%s %zu\n", #T, #f, offsetof(T, f))

static void print_layout(void) {
  SIZE(ShatterModel);
  OFFSET(ShatterModel, dt);
  OFFSET(ShatterModel, contact_friction);
  OFFSET(ShatterModel, plate_poisson_ratio);
  OFFSET(ShatterModel, plate_enabled);
  OFFSET(ShatterModel, breaking_enabled);
  SIZE(ShatterParticle);
  OFFSET(ShatterParticle, velocity);
  OFFSET(ShatterParticle, orientation);
  OFFSET(ShatterParticle, radius);
  OFFSET(ShatterParticle, inertia);
  OFFSET(ShatterParticle, group);
  SIZE(ShatterBeam);
  OFFSET(ShatterBeam, j);
  OFFSET(ShatterBeam, eps_th);
  OFFSET(ShatterBeam, rest_length);
  OFFSET(ShatterBeam, c_j);
  OFFSET(ShatterBeam, overlap);
  SIZE(ShatterBond);
  OFFSET(ShatterBond, eps_th);
  OFFSET(ShatterBond, theta_th);
  SIZE(ShatterReport);
  OFFSET(ShatterReport, time);
  OFFSET(ShatterReport, broken_last_call);
  OFFSET(ShatterReport, plate_force);
  SIZE(ShatterEnergy);
  OFFSET(ShatterEnergy, released_breaking);
  OFFSET(ShatterEnergy, total);
}

/* The error paths: each returns its status and leaves the handle usable. */
static void check_errors(ShatterSim *sim, size_t need) {
  ShatterSim *other = NULL;
  CHECK(shatter_sim_create(NULL, need, 1, 0, NULL, &other) == SHATTER_STATUS_NULL_POINTER);
  CHECK(shatter_sim_create(arena + 1, need, 1, 0, NULL, &other) == SHATTER_STATUS_BAD_ALIGNMENT);
  CHECK(shatter_sim_step(NULL, 1, NULL) == SHATTER_STATUS_NULL_POINTER);
  double xyz[3];
  CHECK(shatter_sim_positions(sim, xyz, 3) == SHATTER_STATUS_BUFFER_TOO_SMALL);
  ShatterModel bad;
  OK(shatter_model_default(&bad));
  bad.dt = -1.0;
  CHECK(shatter_sim_set_model(sim, &bad) == SHATTER_STATUS_BAD_PARAMETER);
  ShatterParticle extra;
  OK(shatter_particle_sphere(0, 0, 1, RADIUS, DENSITY, &extra));
  CHECK(shatter_sim_add_particles(sim, &extra, 1) == SHATTER_STATUS_CAPACITY_EXCEEDED);
  char message[128];
  size_t needed = 0;
  OK(shatter_sim_last_error(sim, message, sizeof message, &needed));
  CHECK(needed > 0 && strstr(message, "particles") != NULL);
  ShatterBond dangling = {0, PARTICLES, 0.01, 0.1};
  CHECK(shatter_sim_add_bonds(sim, &dangling, 1) == SHATTER_STATUS_BAD_INDEX);
  CHECK(strcmp(shatter_status_message(SHATTER_STATUS_OK), "ok") == 0);
  CHECK(strcmp(shatter_status_message(99), "unknown status") == 0);
}

int main(int argc, char **argv) {
  uint64_t steps = argc > 1 ? strtoull(argv[1], NULL, 10) : 2000;
  print_layout();

  size_t need = 0;
  OK(shatter_sim_size(PARTICLES, BEAMS, &need));
  CHECK(shatter_sim_align() <= 64);
  if (need > sizeof arena) {
    fprintf(stderr, "cube.c: the simulation needs %zu bytes, the arena has %zu\n", need, sizeof arena);
    return 1;
  }
  ShatterSim *small = NULL;
  CHECK(shatter_sim_create(arena, need - 1, PARTICLES, BEAMS, NULL, &small) == SHATTER_STATUS_BUFFER_TOO_SMALL);

  ShatterModel model;
  OK(shatter_model_default(&model));
  ShatterSim *sim = NULL;
  OK(shatter_sim_create(arena, sizeof arena, PARTICLES, BEAMS, &model, &sim));

  static ShatterParticle particles[PARTICLES];
  for (int k = 0, n = 0; k < N; k++)
    for (int j = 0; j < N; j++)
      for (int i = 0; i < N; i++, n++) {
        OK(shatter_particle_sphere(i * EDGE, j * EDGE, RADIUS + GAP + k * EDGE, RADIUS, DENSITY, &particles[n]));
        particles[n].velocity[2] = -SPEED;
      }
  OK(shatter_sim_add_particles(sim, particles, PARTICLES));

  static ShatterBond bonds[BEAMS];
  uint32_t m = 0;
  for (uint32_t k = 0; k < N; k++)
    for (uint32_t j = 0; j < N; j++)
      for (uint32_t i = 0; i < N; i++) {
        uint32_t a = i + N * (j + N * k);
        int ok[3] = {i + 1 < N, j + 1 < N, k + 1 < N};
        uint32_t b[3] = {a + 1, a + N, a + N * N};
        for (int d = 0; d < 3; d++)
          if (ok[d]) {
            bonds[m] = (ShatterBond){a, b[d], 0.002 + 0.0002 * (double)(m % 7), 0.02 + 0.002 * (double)(m % 5)};
            m++;
          }
      }
  CHECK(m == BEAMS);
  OK(shatter_sim_add_bonds(sim, bonds, m));

  ShatterReport start, end;
  ShatterEnergy e0, e1;
  OK(shatter_sim_step(sim, 0, &start));
  OK(shatter_sim_energy(sim, &e0));
  OK(shatter_sim_step(sim, steps, &end));
  OK(shatter_sim_energy(sim, &e1));

  static double x[3 * PARTICLES];
  static uint8_t broken[BEAMS];
  OK(shatter_sim_positions(sim, x, 3 * PARTICLES));
  OK(shatter_sim_broken(sim, broken, BEAMS));
  uint64_t flagged = 0;
  double z_min = INFINITY;
  for (int b = 0; b < BEAMS; b++) flagged += broken[b];
  for (int p = 0; p < PARTICLES; p++) z_min = fmin(z_min, x[3 * p + 2]);

  uint64_t hash = 0;
  OK(shatter_sim_state_hash(sim, &hash));
  printf("steps %" PRIu64 " time %.6e s broken %" PRIu64 " of %" PRIu64 " lowest z %.6e m\n", end.step, end.time,
         end.broken, end.beams, z_min);
  printf("energy start %.9e J end %.9e J kinetic %.6e J\n", e0.total, e1.total,
         e1.kinetic_translational + e1.kinetic_rotational);
  printf("hash %016" PRIx64 "\n", hash);

  CHECK(end.step == steps && end.particles == PARTICLES && end.beams == BEAMS);
  CHECK(flagged == end.broken);
  CHECK(isfinite(e1.total) && e1.total > 0.0);
  check_errors(sim, need);

  /* A destroyed handle is refused. */
  OK(shatter_sim_destroy(sim));
  CHECK(shatter_sim_step(sim, 1, NULL) == SHATTER_STATUS_BAD_HANDLE);
  return failures == 0 ? 0 : 1;
}
