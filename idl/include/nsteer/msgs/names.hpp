// Printable names of message enums, shared by every component that reports them (console,
// insertion_runner, ...).
#pragma once

#include <string_view>

#include "control.h"

namespace nsteer::msgs {

// "IDLE", "ARMED", ... "FAULT" (as idl/control.idl without the PHASE_ prefix); "UNKNOWN" otherwise.
std::string_view phase_name(nsteer::control::Phase phase);

}  // namespace nsteer::msgs
