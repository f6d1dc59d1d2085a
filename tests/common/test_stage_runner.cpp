// The stage runner (offline/common/stage_runner) against a reference: a toy model whose state is a
// running sum, in three stages (a fixed length, one that ends on a condition, one with no steps).
// Random stop points, resumed each time, end exactly where the uninterrupted run ends, with every
// stage's begin called once; a checkpoint truncated at every length or with a crafted position is
// refused with a message (io::InputError), never read as something else.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "common/input.hpp"
#include "common/stage_runner.hpp"

using namespace ts;

namespace {

struct Toy {
  std::int64_t sum = 0, steps = 0;
  int begins[3] = {0, 0, 0};  // not checkpointed: counts this process's calls
};

// Builds the run over `t` in `dir`; stop_after = 0 runs to the end.
run::Result run_toy(Toy& t, const std::string& dir, std::int64_t stop_after, bool resume) {
  run::Options o;
  o.dir = dir;
  o.magic = "TSTOYCK1";
  o.checkpoint.resume = resume;
  o.checkpoint.stop_after = stop_after;
  o.checkpoint.fingerprint = "toy";
  o.checkpoint_every = 7;
  o.save = [&](std::ostream& out) {
    io::BinaryWriter w{out};
    w.pod(t.sum);
    w.pod(t.steps);
  };
  o.load = [&](std::istream& in) {
    io::BinaryReader r{in};
    r.pod(t.sum);
    r.pod(t.steps);
  };
  run::Runner runner(o);
  run::Stage a;
  a.name = "fixed";
  a.steps = 40;
  a.begin = [&] { ++t.begins[0]; };
  a.step = [&] { t.sum += ++t.steps; };
  runner.add(a);
  run::Stage b;
  b.name = "until";
  b.steps = 1000;
  b.begin = [&] { ++t.begins[1]; };
  b.step = [&] { t.sum += 3 * ++t.steps; };
  b.done = [&](std::int64_t) { return t.sum > 20000; };
  runner.add(b);
  run::Stage c;
  c.name = "empty";
  c.begin = [&] {
    ++t.begins[2];
    t.sum += 1000000;
  };
  runner.add(c);
  return runner.run();
}

std::string fresh(const std::string& name) {
  const auto p = std::filesystem::temp_directory_path() / ("ts_runner_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

}  // namespace

TEST_CASE("stage runner: random stops and resumes end where the uninterrupted run ends", "[runner]") {
  Toy ref;
  const run::Result full = run_toy(ref, fresh("full"), 0, false);
  REQUIRE(full.finished);
  REQUIRE(ref.sum > 1000000);  // all three stages ran, the empty one's begin included
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const std::string dir = fresh("split" + std::to_string(trial));
    Toy t;
    int begins[3] = {0, 0, 0};
    bool finished = false;
    for (int leg = 0; leg < 50 && !finished; ++leg) {
      t = Toy{};  // a new process: nothing but the checkpoint survives
      const run::Result r = run_toy(t, dir, static_cast<std::int64_t>(1 + rng() % 30), leg > 0);
      for (int k = 0; k < 3; ++k) begins[k] += t.begins[k];
      finished = r.finished;
    }
    REQUIRE(finished);
    CHECK(t.sum == ref.sum);
    CHECK(t.steps == ref.steps);
    for (int k = 0; k < 3; ++k) CHECK(begins[k] == 1);  // a resume does not begin a stage again
  }
}

TEST_CASE("stage runner: a truncated or crafted checkpoint is refused with a message", "[runner]") {
  const std::string dir = fresh("bad");
  Toy t;
  REQUIRE_FALSE(run_toy(t, dir, 45, false).finished);  // a checkpoint inside stage 2
  const std::string path = dir + "/checkpoint.bin";
  std::string good;
  {
    std::ifstream f(path, std::ios::binary);
    good.assign(std::istreambuf_iterator<char>(f), {});
  }
  REQUIRE(good.size() > 40);
  auto write = [&](const std::string& bytes) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f << bytes;
  };
  for (std::size_t n = 0; n < good.size(); ++n) {
    write(good.substr(0, n));
    Toy u;
    INFO("checkpoint truncated to " << n << " of " << good.size() << " bytes");
    CHECK_THROWS_AS(run_toy(u, dir, 0, true), io::InputError);
  }
  // The position: stage index past the run, negative counts.
  const std::size_t pos = 8 + 8 + 3;  // magic, fingerprint length, "toy"
  for (std::int64_t bad : {std::int64_t{7}, std::int64_t{-1}, std::int64_t{1} << 40}) {
    std::string crafted = good;
    std::memcpy(crafted.data() + pos, &bad, sizeof bad);
    write(crafted);
    Toy u;
    INFO("stage index " << bad);
    CHECK_THROWS_AS(run_toy(u, dir, 0, true), io::InputError);
  }
}
