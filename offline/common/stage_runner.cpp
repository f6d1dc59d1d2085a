#include "common/stage_runner.hpp"

#include <chrono>
#include <cstdio>
#include <stdexcept>

#include "common/input.hpp"
#include "common/progress.hpp"

namespace ts::run {

namespace {
// The options' 8-character magic as the checkpoint functions take it.
struct Magic {
  char text[9] = {};
  explicit Magic(const char* m) {
    for (int k = 0; k < 8; ++k) text[k] = m[k];
  }
};

template <class IO>
void position_io(IO& io, Position& p) {
  io.pod(p.stage);
  io.pod(p.in_stage);
  io.pod(p.total);
  io.pod(p.begun);
}
}  // namespace

bool Runner::restore() {
  if (restored_) return resumed_;
  restored_ = true;
  if (!o_.checkpoint.resume) return false;
  if (!o_.magic || !o_.load) throw std::logic_error("Runner: resuming needs a magic and a load function");
  const Magic magic(o_.magic);
  resumed_ = io::read_checkpoint(o_.dir, magic.text, o_.checkpoint.fingerprint, [&](std::istream& in) {
    io::BinaryReader r{in};
    Position p;
    position_io(r, p);
    // (The stage index is checked against the stage list in run(): stages may be added after.)
    if (p.stage < 0 || p.stage > 1000000 || p.in_stage < 0 || p.total < 0 || (p.begun != 0 && p.begun != 1))
      throw std::runtime_error("checkpoint: stage position out of range for this run");
    at_ = p;
    o_.load(in);
  });
  return resumed_;
}

const std::string& Runner::stage_name() const {
  static const std::string none;
  if (stages_.empty()) return none;
  const std::size_t k = static_cast<std::size_t>(at_.stage) < stages_.size() ? static_cast<std::size_t>(at_.stage) : stages_.size() - 1;
  return stages_[k].name;
}

void Runner::checkpoint() {
  if (!o_.magic || !o_.save) return;
  if (o_.before_checkpoint) o_.before_checkpoint();
  const Magic magic(o_.magic);
  io::write_checkpoint(o_.dir, magic.text, o_.checkpoint.fingerprint, [&](std::ostream& out) {
    io::BinaryWriter w{out};
    position_io(w, at_);
    o_.save(out);
  });
}

Result Runner::run() {
  restore();
  if (static_cast<std::size_t>(at_.stage) > stages_.size())
    throw io::InputError(o_.dir + "/checkpoint.bin: stage " + std::to_string(at_.stage) + " of a run with " +
                         std::to_string(stages_.size()) + " stages");
  Result r;
  r.resumed_from = resumed_ ? at_.total : -1;
  const std::int64_t first = at_.total;
  io::Progress progress(o_.progress, o_.progress_total);
  progress.set_enabled(!o_.progress.empty());
  const bool announce = !o_.progress.empty() && stages_.size() > 1;
  const auto t0 = std::chrono::steady_clock::now();
  bool landing = resumed_;  // the first stage entered is the one a resume landed in
  const std::size_t n = stages_.size();
  while (static_cast<std::size_t>(at_.stage) < n) {
    Stage& s = stages_[static_cast<std::size_t>(at_.stage)];
    if (!at_.begun) {
      at_.in_stage = 0;
      if (announce) std::fprintf(stderr, "%s: stage %lld/%zu: %s\n", o_.progress.c_str(),
                                 static_cast<long long>(at_.stage + 1), n, s.name.c_str());
      if (s.begin) s.begin();
      at_.begun = 1;
    } else if (landing && s.resume) {
      s.resume();
    }
    landing = false;
    const bool final_stage = static_cast<std::size_t>(at_.stage) + 1 == n;
    bool last = !s.step || s.steps == 0 || (s.steps < 0 && !s.done) || (s.steps >= 0 && at_.in_stage >= s.steps);
    while (!last) {
      s.step();
      ++at_.in_stage;
      ++at_.total;
      last = (s.steps >= 0 && at_.in_stage >= s.steps);
      if (s.done && s.done(at_.in_stage)) last = true;
      if (s.observe) s.observe(at_.in_stage, last);
      progress.update(at_.total);
      if (last) break;
      if (o_.checkpoint_every > 0 && at_.total % o_.checkpoint_every == 0) checkpoint();
      if (o_.checkpoint.stop_now(at_.total - first)) {
        r.finished = false;
        break;
      }
    }
    if (!r.finished) break;
    const bool stepped = at_.in_stage > 0;
    if (s.end) s.end();
    ++at_.stage;
    at_.in_stage = 0;
    at_.begun = 0;
    if (final_stage || !stepped) continue;
    // Between stages: the cadence and the stop signal as after any other step.
    if (o_.checkpoint_every > 0 && at_.total % o_.checkpoint_every == 0) checkpoint();
    if (o_.checkpoint.stop_now(at_.total - first)) {
      r.finished = false;
      break;
    }
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  progress.finish(at_.total);
  r.steps = at_.total - first;
  checkpoint();
  r.at = at_;
  return r;
}

}  // namespace ts::run
