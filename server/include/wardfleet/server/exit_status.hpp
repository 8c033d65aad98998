#pragma once
// The exit statuses of every `wardfleet` command, in one place (docs/cli.md, "Exit status").
// Each command returns one of these and writes its own messages, one line `wardfleet: error: ...`
// on standard error for each failure. `serve` (server/) returns them too, hence here; they are in
// namespace wardfleet so that cli/ and server/ read them alike.

namespace wardfleet {

inline constexpr int kExitOk = 0;
/// The command ran and its answer is no: a planning outcome other than ok (`route`), or a run
/// that could not go on (DDS could not start, a process of the demo failed).
inline constexpr int kExitFailed = 1;
inline constexpr int kExitRouteNotOk = kExitFailed;
/// Bad input: an unknown command or option, a bad value, a malformed file, an unknown place or
/// robot; for the commands to a server, also a request the server rejected.
inline constexpr int kExitBadInput = 2;
/// An output could not be written (the message names the path).
inline constexpr int kExitOutputFailed = 3;
/// No server answered within --timeout (every command that talks to `wardfleet serve`).
inline constexpr int kExitNoServer = 4;

}  // namespace wardfleet
