/*
 * shatter.h: the C ABI of shatter's DEM kernel (crate shatter-capi).
 *
 * Bonded spheres joined by breakable 3D beams, Hertz contacts and a rigid
 * plate, integrated with a Gear-6 predictor-corrector. The same functions
 * are the exports of the WebAssembly module (shatter_capi.wasm).
 *
 * Memory: nothing is allocated. Ask shatter_sim_size() for the bytes of a
 * simulation, pass one buffer aligned to shatter_sim_align() to
 * shatter_sim_create(); the handle and all arenas live in it. The buffer
 * must stay valid and unmoved while the handle is used.
 *
 * Errors: every function returns a ShatterStatus (0 = ok); a failed call
 * changes nothing but what it documents. shatter_status_message() names a
 * status, shatter_sim_last_error() gives the kernel's detail.
 *
 * Threads: a handle is used by one thread at a time; different handles
 * may be stepped on different threads. Steps run serially; results are
 * bit-identical to the Rust host's for the same input (state hash).
 *
 * Units: SI throughout (m, kg, s, N, Pa, J; angles in rad).
 *
 * Checked in, not generated: kernel/capi/tests/c_abi.rs compiles
 * tests/cube.c against it, compares every struct's size and field offsets
 * with the Rust definitions and checks that the declared functions are
 * exactly the exported ones.
 */
#ifndef SHATTER_H
#define SHATTER_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Result of every call. */
typedef int32_t ShatterStatus;
enum {
  SHATTER_STATUS_OK = 0,
  SHATTER_STATUS_NULL_POINTER = 1,      /* a required pointer is NULL */
  SHATTER_STATUS_BAD_ALIGNMENT = 2,     /* memory or an array is misaligned */
  SHATTER_STATUS_BUFFER_TOO_SMALL = 3,  /* memory < shatter_sim_size(), or an output array too short */
  SHATTER_STATUS_BAD_HANDLE = 4,        /* not a live handle (never created, destroyed, overwritten) */
  SHATTER_STATUS_BAD_ARGUMENT = 5,      /* argument out of range (group > 255, size overflow) */
  SHATTER_STATUS_CAPACITY_EXCEEDED = 6, /* kernel: more particles/beams than the capacity, or a scratch list full */
  SHATTER_STATUS_BAD_PARAMETER = 7,     /* kernel: a parameter out of its physical range */
  SHATTER_STATUS_BAD_INDEX = 8,         /* kernel: a beam refers to a missing particle */
  SHATTER_STATUS_NON_FINITE = 9,        /* kernel: the state became NaN or infinite */
  SHATTER_STATUS_ARENA_MISMATCH = 10,   /* kernel: arena buffers disagree in length */
  SHATTER_STATUS_INTERNAL = 11          /* a bug in the library (caught panic): discard the handle */
};

/* A simulation: model, particles, beams, clock, energy ledger, stepper
 * scratch. Opaque; lives at the start of the caller's buffer. */
typedef struct ShatterSim ShatterSim;

/* The settable model parameters; all others keep the kernel's defaults.
 * Start from shatter_model_default(). */
typedef struct ShatterModel {
  double dt;                     /* time step [s] (default 1e-8) */
  double beam_youngs_modulus;    /* beam Young's modulus E_b [Pa] */
  double beam_diameter;          /* beam diameter D_b [m] */
  double contact_youngs_modulus; /* particle Young's modulus E_p, contacts [Pa] */
  double contact_poisson_ratio;  /* particle Poisson ratio nu_p [-] */
  double contact_friction;       /* Coulomb friction coefficient [-] */
  double plate_height;           /* plate surface z_w [m]; the plate fills z <= z_w */
  double plate_youngs_modulus;   /* plate Young's modulus E_w [Pa] */
  double plate_poisson_ratio;    /* plate Poisson ratio nu_w [-] */
  uint32_t plate_enabled;        /* 1: plate present, 0: none */
  uint32_t breaking_enabled;     /* 1: beams break (Weibull thresholds), 0: unbreakable */
} ShatterModel;                  /* 80 bytes */

/* One particle. Index = loading order. */
typedef struct ShatterParticle {
  double position[3];         /* centre [m] */
  double velocity[3];         /* [m/s] */
  double angular_velocity[3]; /* lab frame [rad/s] */
  double orientation[4];      /* quaternion w, x, y, z (normalised on loading); 1,0,0,0 = identity */
  double radius;              /* [m] */
  double mass;                /* [kg] */
  double inertia;             /* moment of inertia [kg m^2] */
  uint32_t group;             /* motion group: 0 (free) */
  uint32_t reserved;          /* set to 0 */
} ShatterParticle;            /* 136 bytes */

/* One beam with an explicit reference (stress-free) state. Id = loading
 * order over all beams and bonds. */
typedef struct ShatterBeam {
  uint32_t i, j;      /* particle indices */
  double eps_th;      /* Weibull strain threshold [-] */
  double theta_th;    /* Weibull bending-angle threshold [rad] */
  double rest_length; /* l0 [m] */
  double b_i[3];      /* bond direction in i's body frame [-], unit */
  double b_j[3];      /* bond direction in j's body frame [-], unit */
  double c_i[3];      /* twist reference in i's body frame [-], unit, normal to b_i */
  double c_j[3];      /* twist reference in j's body frame [-], unit, normal to b_j */
  double overlap;     /* initial overlap xi0 = max(0, R_i + R_j - l0) [m] */
} ShatterBeam;        /* 136 bytes */

/* A beam whose reference state is the current state of its particles
 * (stress-free as loaded). */
typedef struct ShatterBond {
  uint32_t i, j;   /* particle indices (both loaded already) */
  double eps_th;   /* Weibull strain threshold [-] */
  double theta_th; /* Weibull bending-angle threshold [rad] */
} ShatterBond;     /* 24 bytes */

/* Where a simulation stands. */
typedef struct ShatterReport {
  uint64_t step;             /* steps taken */
  double time;               /* simulated time [s] */
  uint64_t particles;        /* particles loaded */
  uint64_t beams;            /* beams loaded, broken ones included */
  uint64_t broken;           /* beams broken so far */
  uint64_t broken_last_call; /* beams broken by the last shatter_sim_step() */
  uint64_t contacts;         /* particle-particle contacts with a force, last step */
  uint64_t plate_contacts;   /* particles touching the plate, last step */
  double plate_force;        /* total normal force on the plate, last step [N] */
} ShatterReport;             /* 72 bytes */

/* The energy ledger after the last step [J]. */
typedef struct ShatterEnergy {
  double kinetic_translational; /* sum 1/2 m v^2 [J] */
  double kinetic_rotational;    /* sum 1/2 I omega^2 [J] */
  double beam_elastic;          /* intact beams [J] */
  double contact_elastic;       /* Hertz, particle-particle [J] */
  double plate_elastic;         /* Hertz, particle-plate [J] */
  double field_potential;       /* central field (preparation only) [J] */
  double dissipated_contacts;   /* contact damping and friction, accumulated [J] */
  double dissipated_global;     /* global damping, accumulated [J] */
  double released_breaking;     /* carried away by broken beams, accumulated [J] */
  double boundary_work;         /* done by prescribed-velocity particles, accumulated [J] */
  double total;                 /* kinetic + stored + dissipated + released - boundary work [J] */
} ShatterEnergy;                /* 88 bytes */

/* A static NUL-terminated description of a status (never NULL). */
const char *shatter_status_message(int32_t status);

/* Fills *out with the kernel's default model (plate at z = 0, breaking on,
 * dt = 1e-8 s). */
ShatterStatus shatter_model_default(ShatterModel *out);

/* A solid sphere at rest at (x, y, z) [m]: radius [m], density [kg/m^3];
 * m = 4/3 pi R^3 rho, I = 2/5 m R^2, identity orientation, group 0. */
ShatterStatus shatter_particle_sphere(double x, double y, double z, double radius, double density,
                                      ShatterParticle *out);

/* Alignment the simulation's memory must have [bytes]. */
size_t shatter_sim_align(void);

/* Bytes of memory for a simulation of up to max_particles particles and
 * max_beams beams (handle and all arenas), into *bytes. */
ShatterStatus shatter_sim_size(uint32_t max_particles, uint32_t max_beams, size_t *bytes);

/* Creates a simulation in memory (len bytes, aligned to shatter_sim_align(),
 * at least shatter_sim_size()) with model (NULL: defaults) and no particles;
 * *sim gets the handle (it points into memory). Creating again over the
 * same memory replaces the simulation. */
ShatterStatus shatter_sim_create(void *memory, size_t len, uint32_t max_particles, uint32_t max_beams,
                                 const ShatterModel *model, ShatterSim **sim);

/* Marks the handle dead (later calls: SHATTER_STATUS_BAD_HANDLE); its
 * memory may then be reused or freed. Nothing else to release. */
ShatterStatus shatter_sim_destroy(ShatterSim *sim);

/* Replaces the model; a new dt rescales the integrator's state; the next
 * step re-primes. */
ShatterStatus shatter_sim_set_model(ShatterSim *sim, const ShatterModel *model);

/* Fills *out with the simulation's model. */
ShatterStatus shatter_sim_model(ShatterSim *sim, ShatterModel *out);

/* Appends count particles; stops at the first the kernel refuses (those
 * before it stay loaded). */
ShatterStatus shatter_sim_add_particles(ShatterSim *sim, const ShatterParticle *particles, size_t count);

/* Appends count beams with explicit reference states. */
ShatterStatus shatter_sim_add_beams(ShatterSim *sim, const ShatterBeam *beams, size_t count);

/* Appends count beams whose reference is the particles' current state. */
ShatterStatus shatter_sim_add_bonds(ShatterSim *sim, const ShatterBond *bonds, size_t count);

/* Runs steps time steps (priming the integrator first if the state is new
 * or changed; steps = 0 only primes); fills *report unless it is NULL. */
ShatterStatus shatter_sim_step(ShatterSim *sim, uint64_t steps, ShatterReport *report);

/* Fills *out with the current counters. */
ShatterStatus shatter_sim_report(ShatterSim *sim, ShatterReport *out);

/* Particle centres [m] as x, y, z triples into out (len doubles >= 3 per
 * particle). */
ShatterStatus shatter_sim_positions(ShatterSim *sim, double *out, size_t len);

/* Particle velocities [m/s] as x, y, z triples into out (len doubles >= 3
 * per particle). */
ShatterStatus shatter_sim_velocities(ShatterSim *sim, double *out, size_t len);

/* Moves every particle to the centres in xyz [m] (x, y, z triples, len =
 * 3 per particle); the next step re-primes. Loading the beams first and
 * moving after keeps references computed where a specimen was made. */
ShatterStatus shatter_sim_set_positions(ShatterSim *sim, const double *xyz, size_t len);

/* Sets every particle's velocity from xyz [m/s] (x, y, z triples, len = 3
 * per particle); the next step re-primes. */
ShatterStatus shatter_sim_set_velocities(ShatterSim *sim, const double *xyz, size_t len);

/* One byte per beam, indexed by beam id: 1 broken, 0 intact (len >= beams). */
ShatterStatus shatter_sim_broken(ShatterSim *sim, uint8_t *out, size_t len);

/* Fills *out with the energy ledger after the last step (or priming). */
ShatterStatus shatter_sim_energy(ShatterSim *sim, ShatterEnergy *out);

/* 64-bit FNV-1a hash of the complete dynamic state (Nordsieck vectors,
 * beam order and broken flags, clock) into *out: equal to the Rust host's
 * state_hash, so equal values mean bit-identical runs. */
ShatterStatus shatter_sim_state_hash(ShatterSim *sim, uint64_t *out);

/* The kernel's message for this handle's last error (empty if none),
 * NUL-terminated, truncated to len bytes; *needed (unless NULL) gets its
 * full length without the NUL. */
ShatterStatus shatter_sim_last_error(ShatterSim *sim, char *buf, size_t len, size_t *needed);

#ifdef __cplusplus
}
#endif

#endif /* SHATTER_H */
