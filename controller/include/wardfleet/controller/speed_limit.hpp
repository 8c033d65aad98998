#pragma once
// The server's speed limit on a command (docs/server.md, "ISN silence"): the coordinator's API has
// no per-robot speed limit yet, so the server enforces one on the MPC's output. Each wheel's
// acceleration is bounded so that its speed one control period after the command takes effect,
// starting from the predicted state, does not exceed the limit; a wheel already faster is slowed
// at up to `max_deceleration`. Steering is left as the MPC chose it. The command's horizon is
// clipped to the limit likewise, so that what the other robots are told stays close to what this
// one will do.

#include "wardfleet/controller/types.hpp"

namespace wardfleet::controller {

/// `u` with a_f and a_r bounded so that |v_f|, |v_r| of `x` reach at most `v_limit` after `dt`
/// seconds; unchanged when v_limit is +infinity. `max_deceleration` > 0 (m/s^2) bounds the
/// braking it adds.
controller::Input LimitSpeed(const controller::Input& u, const controller::State& x, double v_limit,
                             double dt, double max_deceleration);

}  // namespace wardfleet::controller
