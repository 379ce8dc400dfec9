#pragma once
// `cascade run`'s one time loop over any system (DemSystem, MeshSystem, World, the models):
// steps in chunks to the next frame, checkpoint or boundary event, the progress line, Ctrl-C,
// the last good state written when a run blows up. Used by run_command.cpp only.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <functional>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/io/dem_output.hpp"
#include "cascade/io/scene.hpp"
#include "cascade/parallel/processes.hpp"

namespace cascade::app {

inline volatile std::sig_atomic_t g_interrupted = 0;
inline void on_interrupt(int) { g_interrupted = 1; }

using Clock = std::chrono::steady_clock;

// Step, simulated time, steps/s and ETA: redrawn in place on a terminal, otherwise a plain
// line every tenth of the run. The rate is the recent one — over the last few seconds on a
// terminal, over the last tenth otherwise — so that the ETA follows a run that slows down as
// its contacts build up (a settling pile) instead of the average since the start.
class Progress {
 public:
  Progress(std::uint64_t first, std::uint64_t last)
      : first_(first), last_(last), terminal_(isatty(STDERR_FILENO) != 0), start_(Clock::now()), shown_(start_) {
    samples_[0] = {first, start_};
    count_ = 1;
  }
  void update(std::uint64_t step, double time) {
    const auto now = Clock::now();
    const bool due = terminal_ ? now - shown_ > std::chrono::milliseconds(200)
                               : (step - first_) * 10 / std::max<std::uint64_t>(1, last_ - first_) > tenth_;
    if (!due && step != last_) return;
    shown_ = now;
    tenth_ = (step - first_) * 10 / std::max<std::uint64_t>(1, last_ - first_);
    // The oldest sample kept (a terminal keeps 30, about 6 s; plain lines the last one).
    const Sample& from = samples_[count_ < kSamples ? 0 : next_];
    const double span = std::chrono::duration<double>(now - from.at).count();
    const double rate = span > 0 ? double(step - from.step) / span : 0.0;
    const double eta = rate > 0 ? double(last_ - step) / rate : 0.0;
    if (terminal_ && count_ < kSamples) {
      samples_[count_++] = {step, now};
    } else if (terminal_) {
      samples_[next_] = {step, now};  // over the oldest
      next_ = (next_ + 1) % kSamples;
    } else {
      samples_[0] = {step, now};
    }
    const double fraction = double(step - first_) / double(std::max<std::uint64_t>(1, last_ - first_));
    if (terminal_) {
      char bar[31];
      const int filled = static_cast<int>(fraction * 30);
      for (int i = 0; i < 30; ++i) bar[i] = i < filled ? '#' : '.';
      bar[30] = 0;
      std::fprintf(stderr, "\r[%s] step %llu/%llu  t = %.4g s  %.0f steps/s  ETA %.0f s   ", bar,
                   static_cast<unsigned long long>(step), static_cast<unsigned long long>(last_), time, rate, eta);
      if (step == last_) std::fputc('\n', stderr);
    } else {
      std::fprintf(stderr, "step %llu/%llu (%3.0f%%)  t = %.4g s  %.0f steps/s  ETA %.0f s\n",
                   static_cast<unsigned long long>(step), static_cast<unsigned long long>(last_), 100 * fraction,
                   time, rate, eta);
    }
    std::fflush(stderr);
  }
  void finish_line() const {
    if (terminal_) std::fputc('\n', stderr);
  }

 private:
  struct Sample {
    std::uint64_t step;
    Clock::time_point at;
  };
  static constexpr std::size_t kSamples = 30;
  std::uint64_t first_, last_;
  bool terminal_;
  Clock::time_point start_, shown_;
  std::uint64_t tenth_ = 0;
  std::array<Sample, kSamples> samples_{};
  std::size_t count_ = 0, next_ = 0;  // samples kept; once full, the slot of the oldest
};

// The time loop both kinds of scene share: frames every `every` steps (`frame(true)`: the
// files and a stats.csv row; `frame(false)`, every `stats_every` steps between: the row), the last good state kept
// (written as a checkpoint if the run blows up), checkpoints every `checkpoint_every` steps and
// at the end, Ctrl-C saving the state. `checkpoint(state)` writes one and returns its path.
struct LoopResult {
  int status = 0;
  double wall = 0;
  std::uint64_t steps_done = 0;
};

// What happens at step boundaries besides stepping (insertion and outlets): `next(step)` is the
// first step after `step` with work, `at(step)` does it, `keep()` remembers its state with the
// last good one.
struct Boundaries {
  std::function<std::uint64_t(std::uint64_t)> next;
  std::function<void(std::uint64_t)> at;
  std::function<void()> keep;
  std::function<bool(std::uint64_t)> checkpoint;  // an [[events]] checkpoint at this step
};

// Both hooks in turn (events first, then insertion and outlets).
inline Boundaries both(Boundaries a, Boundaries b) {
  if (!a.at) return b;
  if (!b.at) return a;
  return {[a, b](std::uint64_t s) { return std::min(a.next(s), b.next(s)); },
          [a, b](std::uint64_t s) { a.at(s), b.at(s); },
          [a, b] {
            if (a.keep) a.keep();
            if (b.keep) b.keep();
          },
          [a, b](std::uint64_t s) { return (a.checkpoint && a.checkpoint(s)) || (b.checkpoint && b.checkpoint(s)); }};
}

template <class System, class Frame, class Checkpoint>
LoopResult time_loop(System& sys, const Scene& scene, bool resuming, std::size_t n, double dt, const char* noun,
                     Frame&& frame, Checkpoint&& checkpoint, double warn_above = 0.15, const Boundaries& between = {}) {
  const double ratio = dt / sys.critical_time_step();
  const bool root = process_rank() == 0;  // the others run quietly
  if (ratio > warn_above && root)
    std::fprintf(stderr, "cascade run: warning: dt is %.2f of the critical time step %.3g s (above %.2g)\n", ratio,
                 sys.critical_time_step(), warn_above);
  if (sys.step_count() > scene.steps)
    throw Error("the checkpoint is at step " + std::to_string(sys.step_count()) + ", beyond the run's " +
                std::to_string(scene.steps) + " steps");
  const std::uint64_t every = scene.output.every > 0 ? scene.output.every : std::max<std::uint64_t>(1, scene.steps / 100);
  const std::uint64_t rows = scene.output.stats_every;  // stats.csv rows between frames; 0: none
  if (!resuming) frame(true);
  if (root)
    std::fprintf(stderr, "cascade run: %s, %zu %s, %llu steps of %.3g s (%.2f of the critical step), %d process(es) x %d thread(s), output in %s\n",
                 scene.source.c_str(), n, noun, static_cast<unsigned long long>(scene.steps), dt, ratio, process_count(),
                 thread_count(), scene.output.dir.c_str());
  // Every checkpoint written, then the old ones beyond [output] keep_checkpoints removed.
  auto save = [&](const typename System::State& state) {
    const std::string path = checkpoint(state);
    if (root && scene.output.keep_checkpoints > 0) prune_checkpoints(scene.output.dir, scene.output.keep_checkpoints, path);
    note_progress(sys.step_count(), path);  // for the message should another process be lost
    return path;
  };
  if (between.at) between.at(sys.step_count());  // what is due where the run starts (or resumes)
  typename System::State last_good = sys.state();
  if (between.keep) between.keep();
  g_interrupted = 0;
  auto previous = std::signal(SIGINT, on_interrupt);
  const std::uint64_t first = sys.step_count();
  Progress progress(first, scene.steps);
  const auto start = Clock::now();
  LoopResult r;
  while (sys.step_count() < scene.steps) {
    try {
      // Up to the next frame, checkpoint or the end, and at most kChunk steps between looks at
      // the progress bar and Ctrl-C; a system with advance() runs them with fused kick passes.
      constexpr std::uint64_t kChunk = 32;
      const std::uint64_t now = sys.step_count();
      std::uint64_t next = std::min({scene.steps, (now / every + 1) * every, now + kChunk});
      if (const std::uint64_t c = scene.output.checkpoint_every; c > 0) next = std::min(next, (now / c + 1) * c);
      if (rows > 0) next = std::min(next, (now / rows + 1) * rows);
      if (between.next) next = std::min(next, between.next(now));
      if constexpr (requires { sys.advance(next - now); })
        sys.advance(next - now);
      else
        for (std::uint64_t s = now; s < next; ++s) sys.step();
    } catch (const Error& e) {
      progress.finish_line();
      std::signal(SIGINT, previous);
      // An error on one process only cannot wait for the others to write their parts.
      const bool collective = dynamic_cast<const CollectiveError*>(&e) != nullptr;
      if (process_count() > 1 && !collective) throw;
      const std::string path = save(last_good);
      const std::string message = std::string(e.what()) + "\nthe last good state (step " +
                                  std::to_string(last_good.step) + ") is in " + path +
                                  "; resume with --resume after fixing the scene";
      if (collective) throw CollectiveError(message);
      throw Error(message);
    }
    const std::uint64_t step = sys.step_count();
    // One copy of the state besides the system's at any time (a large run's memory): the old
    // last good state goes before the new one is taken, and a checkpoint's state becomes it.
    const bool checkpoint_now = scene.output.checkpoint_every > 0 && step % scene.output.checkpoint_every == 0;
    if (step % every == 0 || step == scene.steps) {
      last_good = {};  // (the frame makes copies of its own; a frame that fails ends the run anyway)
      frame(true);
      if (!checkpoint_now) last_good = sys.state();
      if (between.keep) between.keep();
    } else if (rows > 0 && step % rows == 0) {
      frame(false);  // a stats.csv row only
    }
    if (checkpoint_now) {
      last_good = {};
      last_good = sys.state();
      save(last_good);
      if (between.keep) between.keep();
    }
    // Insertion and outlets after the frame and the checkpoint of this step: a run resumed
    // from that checkpoint does them first, the same way.
    if (between.checkpoint && between.checkpoint(step) && !(scene.output.checkpoint_every > 0 &&
                                                            step % scene.output.checkpoint_every == 0))
      save(sys.state());
    if (between.at && step < scene.steps) {
      try {
        between.at(step);
      } catch (const Error& e) {
        progress.finish_line();
        std::signal(SIGINT, previous);
        throw Error(std::string(e.what()) + " (at step " + std::to_string(step) + ")");
      }
    }
    if (root) progress.update(step, sys.time());
    note_progress(step, "");
    // Under mpirun every process must leave the loop at the same step (the state is gathered).
    if (process_count() > 1 ? on_any_process(g_interrupted != 0) : g_interrupted != 0) {
      progress.finish_line();
      const std::string path = save(sys.state());
      std::fprintf(stderr, "cascade run: interrupted at step %llu; state saved in %s\n",
                   static_cast<unsigned long long>(step), path.c_str());
      r.status = 130;
      break;
    }
  }
  std::signal(SIGINT, previous);
  if (r.status == 0) {  // the final state
    last_good = {};
    save(sys.state());
  }
  r.wall = std::chrono::duration<double>(Clock::now() - start).count();
  r.steps_done = sys.step_count() - first;
  return r;
}

}  // namespace cascade::app
