/* An example device plugin in plain C (the ABI of teleop_device_plugin.h): a virtual handle of
 * mass 0.1 kg on a spring of 20 N/m to the origin, pushed by the force written, integrated at each
 * read over the time since the previous read (semi-implicit Euler, capped at 10 ms). A real
 * driver would read its encoders in read_state and set its motor currents in write_force. */
#include <teleop/device/teleop_device_plugin.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct teleop_device {
  double position[3], velocity[3], force[3];
  int64_t last_ns;
  int started;
  char error[128];
};

static const double kMass = 0.1;     /* kg */
static const double kSpring = 20.0;  /* N/m */
static const double kMaxForce = 2.0; /* N */

static teleop_device* Create(const char* config_path, char* error, size_t error_size) {
  teleop_device* d = (teleop_device*)calloc(1, sizeof(teleop_device));
  (void)config_path;
  if (d == NULL) {
    if (error != NULL && error_size > 0) snprintf(error, error_size, "out of memory");
    return NULL;
  }
  d->position[0] = 0.01; /* Starts 1 cm off the spring's rest. */
  return d;
}

static void Destroy(teleop_device* d) { free(d); }

static int GetLimits(const teleop_device* d, teleop_device_limits* l) {
  if (d == NULL || l == NULL) return TELEOP_DEVICE_INVALID_ARGUMENT;
  memset(l, 0, sizeof(*l));
  l->max_force = kMaxForce;
  return TELEOP_DEVICE_OK;
}

static int ReadState(teleop_device* d, int64_t now_ns, teleop_device_state* s) {
  int i;
  if (d == NULL || s == NULL) return TELEOP_DEVICE_INVALID_ARGUMENT;
  if (d->started) {
    double dt = (double)(now_ns - d->last_ns) * 1e-9;
    if (dt < 0.0) dt = 0.0;
    if (dt > 0.01) dt = 0.01;
    for (i = 0; i < 3; ++i) {
      d->velocity[i] += dt * (d->force[i] - kSpring * d->position[i]) / kMass;
      d->position[i] += dt * d->velocity[i];
    }
  }
  d->started = 1;
  d->last_ns = now_ns;
  memset(s, 0, sizeof(*s));
  for (i = 0; i < 3; ++i) {
    s->position[i] = d->position[i];
    s->velocity[i] = d->velocity[i];
  }
  return TELEOP_DEVICE_OK;
}

static int WriteForce(teleop_device* d, const double force[3], uint32_t flags) {
  int i;
  (void)flags;
  if (d == NULL || force == NULL) return TELEOP_DEVICE_INVALID_ARGUMENT;
  for (i = 0; i < 3; ++i) {
    if (!isfinite(force[i])) {
      snprintf(d->error, sizeof(d->error), "non-finite force component %d", i);
      d->force[0] = d->force[1] = d->force[2] = 0.0;
      return TELEOP_DEVICE_INVALID_ARGUMENT;
    }
  }
  for (i = 0; i < 3; ++i) d->force[i] = force[i];
  d->error[0] = '\0';
  return TELEOP_DEVICE_OK;
}

static const char* LastError(const teleop_device* d) { return d != NULL ? d->error : "null"; }

static const teleop_device_plugin kTable = {TELEOP_DEVICE_ABI_VERSION,
                                            sizeof(teleop_device_plugin),
                                            "example_spring",
                                            Create,
                                            Destroy,
                                            GetLimits,
                                            ReadState,
                                            WriteForce,
                                            LastError};

const teleop_device_plugin* teleop_device_plugin_entry(uint32_t host_abi_version) {
  return host_abi_version == TELEOP_DEVICE_ABI_VERSION ? &kTable : NULL;
}
