// Checkpoint files of long runs (DEM scenes, FE cases): DIR/checkpoint.bin holds an 8-byte
// magic naming the kind, the fingerprint of the input file it was written for, then the body.
// Written to a temporary file, synced and renamed, so a crash never leaves a torn checkpoint.
#pragma once

#include <cstdint>
#include <functional>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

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

// Makes `tmp` durable and renames it over `path`: fsync of the file, rename, fsync of the
// directory, so after a crash at any point `path` holds either its old or its new contents.
void durable_replace(const std::string& tmp, const std::string& path);

void write_checkpoint(const std::string& dir, const char (&magic)[9], const std::string& fingerprint,
                      const std::function<void(std::ostream&)>& body);

// false when DIR/checkpoint.bin does not exist. Throws InputError (exit 2) for another kind of
// file, another input's fingerprint, or a body that does not fit (body throws runtime_error).
bool read_checkpoint(const std::string& dir, const char (&magic)[9], const std::string& fingerprint,
                     const std::function<void(std::istream&)>& body);

// Binary writer and reader of checkpoint bodies with the same interface, so a model lists its
// state once (a template over the two) for save and load. pod: one trivially copyable value;
// vec: a vector with its length; same: a vector whose length the input file fixes (a different
// one on reading means the checkpoint is of another input).
struct BinaryWriter {
  std::ostream& o;
  template <class T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    o.write(reinterpret_cast<const char*>(&v), sizeof v);
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    pod(static_cast<std::uint64_t>(v.size()));
    if (!v.empty()) o.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
  }
  template <class T>
  void same(const std::vector<T>& v, const char*) { vec(v); }
};

struct BinaryReader {
  std::istream& in;
  template <class T>
  void pod(T& v) {
    in.read(reinterpret_cast<char*>(&v), sizeof v);
    if (!in) throw std::runtime_error("checkpoint: truncated");
  }
  template <class T>
  void vec(std::vector<T>& v) {
    std::uint64_t n = 0;
    pod(n);
    if (n > (std::uint64_t{1} << 34) / sizeof(T)) throw std::runtime_error("checkpoint: corrupt array length");
    v.resize(static_cast<std::size_t>(n));
    if (n) in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
    if (!in) throw std::runtime_error("checkpoint: truncated");
  }
  template <class T>
  void same(std::vector<T>& v, const char* what) {
    const std::size_t before = v.size();
    vec(v);
    if (v.size() != before) throw std::runtime_error(std::string("checkpoint: ") + what + " count differs from this input");
  }
};

}  // namespace ts::io
