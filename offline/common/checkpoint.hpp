// Checkpoint files of long runs (DEM scenes, FE cases): DIR/checkpoint.bin holds an 8-byte
// magic naming the kind, the fingerprint of the input file it was written for, then the body.
// Written to a temporary file and renamed, so a crash never leaves a torn checkpoint.
#pragma once

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>

namespace ts::io {

// How a long run checkpoints, stops and resumes (the dem and fem commands).
struct CheckpointOptions {
  std::int64_t every = 0;          // steps between checkpoints; 0: the run's own default
  bool resume = false;             // continue from DIR/checkpoint.bin when it exists
  std::int64_t stop_after = 0;     // stop, checkpointed, after this many steps of this run
  std::string fingerprint;         // of the input file; a checkpoint of another is refused
  const volatile int* stop = nullptr;  // set by a signal handler: checkpoint and stop
  bool stop_now(std::int64_t steps_this_run) const {
    return (stop && *stop) || (stop_after > 0 && steps_this_run >= stop_after);
  }
};

void write_checkpoint(const std::string& dir, const char (&magic)[9], const std::string& fingerprint,
                      const std::function<void(std::ostream&)>& body);

// false when DIR/checkpoint.bin does not exist. Throws InputError (exit 2) for another kind of
// file, another input's fingerprint, or a body that does not fit (body throws runtime_error).
bool read_checkpoint(const std::string& dir, const char (&magic)[9], const std::string& fingerprint,
                     const std::function<void(std::istream&)>& body);

}  // namespace ts::io
