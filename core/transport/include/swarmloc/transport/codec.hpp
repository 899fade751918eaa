// Versioned JSON payloads for transport messages.
//
//   {"v": 1, "kind": "measurement", "unit": "S1", "epoch": 7, "seq": 42, "t": 12.5,
//    "target": "S2", "rho": 2558.4, "theta": -2.3623, "sigma_rho": 10.0, "sigma_theta": 0.002}
//   {"v": 1, "kind": "pose", "unit": "S2", ..., "x": 1, "y": 2, "phi": 0.3,
//    "cov": [9 numbers] (or [4 numbers] when "phi" is absent), "known": false}
//   {"v": 1, "kind": "schedule", "unit": "S2", ..., "slots": [{"target": "S1", "start": 3.0,
//   "end": 3.5,
//    "hint": {"bearing": -1.5708, "sigma": 0.05}}]}          ("target" and "hint" optional)
//   {"v": 1, "kind": "time_request", "unit": "S2", "epoch": 7, "seq": 3, "t": 0,
//    "sync": {"synced": false, "offset_s": 0, "sigma_s": 0, "rtt_s": 0, "drift_ppm": 0, "age_s": 0,
//    "samples": 0}}
//   {"v": 1, "kind": "time_reply", "unit": "S2", "epoch": 99, "seq": 12, "t": 5021.250731,
//    "request_epoch": 7, "request_seq": 3, "t2": 5021.250702}
//
// Versioning: "v" changes when a field changes meaning or becomes required; an optional field
// added within a version (the slot's "hint") is ignored by receivers that predate it, and
// payloads without it decode as before.
//
// decode() validates everything a network peer could get wrong or forge — size, schema
// version, kind, ids, finite numbers, ranges, array sizes — and rejects with a reason that
// names the field (hal::ErrorKind::protocol). It never throws.
#pragma once

#include <string>
#include <string_view>

#include "swarmloc/hal/result.hpp"
#include "swarmloc/transport/messages.hpp"

namespace swarmloc::transport {

// Fails (invalid_argument, naming the field) when the message would not pass decode().
hal::Result<std::string> encode(const Message& message);
hal::Result<Message> decode(std::string_view payload);

// The checks decode() applies, usable on a message built in-process.
hal::Status validate(const Message& message);

}  // namespace swarmloc::transport
