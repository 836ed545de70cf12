/*
 * The C ABI of a teleop device plugin (docs/devices.md). Plain C, stable across compilers:
 * a shared library that drives a haptic device (OpenHaptics, Force Dimension, a lab's own driver)
 * exports ONE function, `teleop_device_plugin_entry`, returning a table of functions. master_node
 * loads it by path (`master.device: plugin`, `master.device_plugin: PATH`) with dlopen.
 *
 * Units: SI everywhere (m, m/s, N), times CLOCK_MONOTONIC ns of the host.
 *
 * Threading and real-time contract:
 *   - create/destroy/get_limits are called once, from the node's main thread, outside the loop;
 *     they may block, allocate and log.
 *   - read_state and write_force are called from the node's 1 kHz loop thread only, once each per
 *     cycle, in that order (read, then write), never concurrently with each other or with
 *     create/destroy. Together they must return well within the period (budget: 100 us of the
 *     1 ms): no blocking I/O, no unbounded locks, no allocation, no logging. A device whose
 *     driver has its own servo thread hands values over through a lock-free slot.
 *   - last_error may be called from the loop thread after a failing call; the string stays valid
 *     until the next call on the same device.
 *   - Return codes: TELEOP_DEVICE_OK, or an error code below. A failing write_force means the
 *     device could not render the force; the node then writes zero on the next cycles and reports
 *     the device error (docs/devices.md).
 */
#ifndef TELEOP_DEVICE_PLUGIN_H
#define TELEOP_DEVICE_PLUGIN_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Version of this ABI; a plugin built against another version is refused at load. */
#define TELEOP_DEVICE_ABI_VERSION 1u
/** Name of the one exported entry point. */
#define TELEOP_DEVICE_ENTRY_POINT "teleop_device_plugin_entry"

/** Return codes. */
#define TELEOP_DEVICE_OK 0
#define TELEOP_DEVICE_NOT_READY 1           /**< Not calibrated / homed / powered yet. */
#define TELEOP_DEVICE_COMMUNICATION_ERROR 2 /**< Lost the link to the hardware. */
#define TELEOP_DEVICE_FAULT 3               /**< The device latched a fault (e.g. overheat). */
#define TELEOP_DEVICE_INVALID_ARGUMENT 4    /**< Null pointer or non-finite force. */

/** write_force flags. */
#define TELEOP_DEVICE_FLAG_ENGAGED 1u /**< A command source is adopted: the loop is closed. */

/** Opaque device handle, owned by the plugin. */
typedef struct teleop_device teleop_device;

/** The device's state at the time of read_state. */
typedef struct teleop_device_state {
  double position[3];   /**< Handle position x_m in the device frame, m. */
  double velocity[3];   /**< Handle velocity, m/s. */
  double hand_force[3]; /**< Force of the hand on the handle, N (0 when not measured). */
  uint32_t buttons;     /**< Bit 0: clutch. */
  uint32_t reserved;    /**< 0. */
} teleop_device_state;

/** Fixed limits of the device (constant over its life). */
typedef struct teleop_device_limits {
  double max_force;        /**< Largest force norm the device renders, N (> 0). */
  double max_velocity;     /**< Largest handle speed measured, m/s (0: unknown). */
  double workspace_min[3]; /**< Workspace box, m (min = max = 0: unknown). */
  double workspace_max[3];
} teleop_device_limits;

/** The table a plugin returns. All function pointers are non-null. */
typedef struct teleop_device_plugin {
  uint32_t abi_version; /**< TELEOP_DEVICE_ABI_VERSION the plugin was built with. */
  uint32_t struct_size; /**< sizeof(teleop_device_plugin) of the plugin's build. */
  const char* name;     /**< Short name of the device family, e.g. "simulated". */
  /** Opens the device. `config_path`: the node's YAML configuration file ("" for defaults); the
   *  plugin may read its own keys from it. On failure returns NULL and writes a message naming
   *  what is wrong into `error` (at most `error_size` bytes, NUL-terminated). */
  teleop_device* (*create)(const char* config_path, char* error, size_t error_size);
  /** Zero force, then closes the device and frees the handle. NULL is a no-op. */
  void (*destroy)(teleop_device* device);
  int (*get_limits)(const teleop_device* device, teleop_device_limits* limits);
  /** The state at `now_ns` (a simulated device advances its physics to this time). */
  int (*read_state)(teleop_device* device, int64_t now_ns, teleop_device_state* state);
  /** Force to render from now until the next write, N, in the device frame. */
  int (*write_force)(teleop_device* device, const double force[3], uint32_t flags);
  /** Message of the last failure on this device ("" when none). Never NULL. */
  const char* (*last_error)(const teleop_device* device);
} teleop_device_plugin;

typedef const teleop_device_plugin* (*teleop_device_plugin_entry_fn)(uint32_t host_abi_version);

/** The one function a plugin exports. Returns the plugin's table (static storage), or NULL when
 *  it cannot serve `host_abi_version`. */
#if defined(__GNUC__)
__attribute__((visibility("default")))
#endif
const teleop_device_plugin*
teleop_device_plugin_entry(uint32_t host_abi_version);

#ifdef __cplusplus
}
#endif

#endif /* TELEOP_DEVICE_PLUGIN_H */
