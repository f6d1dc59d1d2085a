// One stage runner for every long run (DEM scenes, FE cases, sample preparation, the coupled
// model): a list of stages, as LAMMPS runs `run N` blocks with fixes added and removed between
// them. Each stage has what it sets up on entry, its step, its end condition and its observers;
// the runner owns what they all share: resume, checkpoint cadence, the stop signal, progress and
// the position (stage, step in stage, step overall) that a checkpoint records beside the model.
//
// Checkpoint (common/checkpoint.hpp): magic, fingerprint, then the runner's position, then the
// model's state (Options::save). A resume reads the position and the model, and continues inside
// the stage it was in without calling that stage's `begin` again (its effects are in the model's
// state); `resume` re-applies what a stage set that the model does not save (settings such as a
// friction or the loads of an FE model).
#pragma once

#include <cstdint>
#include <functional>
#include <istream>
#include <ostream>
#include <string>
#include <vector>

#include "common/checkpoint.hpp"

namespace ts::run {

struct Stage {
  std::string name;
  // Most steps of the stage (-1: until `done`). A stage with neither ends after `begin`.
  std::int64_t steps = -1;
  std::function<void()> begin;   // on entering the stage
  std::function<void()> resume;  // instead of begin, when a resume lands inside the stage
  std::function<void()> step;    // advances the model one step
  // After step k of the stage (1-based): true ends the stage early.
  std::function<bool(std::int64_t k)> done;
  // After step k of the stage and after `done` was asked; `last` says the stage ends with it.
  std::function<void(std::int64_t k, bool last)> observe;
  std::function<void()> end;     // on leaving the stage, after its last step
};

struct Options {
  std::string dir;                 // where checkpoint.bin lives
  const char* magic = nullptr;     // 8 characters naming the kind of run and its layout
  io::CheckpointOptions checkpoint;
  // Steps (overall) between checkpoints; 0: none but at a stop and at the end.
  std::int64_t checkpoint_every = 0;
  std::function<void(std::ostream&)> save;  // the model's state
  std::function<void(std::istream&)> load;
  // Before each checkpoint: make the outputs durable up to this step (flush CSVs, events).
  std::function<void()> before_checkpoint;
  // Progress line ("dem", "fem", "sample"): stage, step, rate, ETA. Empty: none.
  std::string progress;
  std::int64_t progress_total = 0;  // expected steps overall, for the ETA (0: unknown)
};

struct Position {
  std::int64_t stage = 0;      // index into the stage list
  std::int64_t in_stage = 0;   // steps done in that stage
  std::int64_t total = 0;      // steps done overall
  std::int64_t begun = 0;      // 1: the stage's begin has run
};

struct Result {
  bool finished = true;            // false: stopped early, checkpointed, resumable
  std::int64_t resumed_from = -1;  // overall step the run continued from (-1: from the start)
  std::int64_t steps = 0;          // steps taken in this run
  double seconds = 0.0;            // wall time of the stepping
  Position at;                     // where the run stopped or ended
};

class Runner {
 public:
  explicit Runner(Options o) : o_(std::move(o)) {}
  void add(Stage s) { stages_.push_back(std::move(s)); }
  Stage& stage(std::size_t k) { return stages_.at(k); }
  std::size_t stage_count() const { return stages_.size(); }
  // The options may be completed after the constructor (outputs made once restore() says
  // whether the run resumes).
  Options& options() { return o_; }

  // Reads DIR/checkpoint.bin when resuming (false when there is none); call before run() when the
  // caller must know before it prepares its outputs, otherwise run() does it.
  bool restore();
  bool resumed() const { return resumed_; }
  const Position& position() const { return at_; }
  // Name of the stage being run (or the last one).
  const std::string& stage_name() const;

  Result run();
  void checkpoint();  // writes the position and the model now

 private:
  Options o_;
  std::vector<Stage> stages_;
  Position at_;
  bool restored_ = false, resumed_ = false;
};

}  // namespace ts::run
