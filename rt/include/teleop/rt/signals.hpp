#pragma once
// The stop request of a process: SIGINT and SIGTERM set one lock-free flag that loops poll.
// Every program of the project (nodes, the teleop CLI, benchmarks) installs these handlers.

namespace teleop::rt {

/// Installs handlers for SIGINT and SIGTERM that request a stop (async-signal-safe). Setup only.
void InstallStopHandlers();
/// True once SIGINT or SIGTERM arrived or RequestStop() was called. Lock-free, safe in loops.
bool StopRequested() noexcept;
/// Requests a stop from inside the process (as a signal would).
void RequestStop() noexcept;

}  // namespace teleop::rt
