#pragma once
// The one time loop of a run over any system (DemSystem, MeshSystem, World, the models): steps
// in chunks to the next frame, checkpoint or boundary event, the progress line, Ctrl-C, the
// last good state written when a run blows up. Internal to src/run.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <functional>
#include <optional>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/dem/step_backend.hpp"
#include "cascade/io/dem_output.hpp"
#include "cascade/io/scene.hpp"
#include "cascade/parallel/processes.hpp"
#include "cascade/run/simulation.hpp"

namespace cascade::run_detail {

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

using LoopResult = RunResult;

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

// The time loop of one run, in pieces: run_to(last) steps to `last` (the first call starts the
// run: its first frame, the banner, what is due at the first step), save_now() writes a
// checkpoint of the current state, finish() the final one. `cascade run` calls run_to(steps)
// once; the Python module as often as its user steps. On the way: frames every [output] every
// steps (`frame(true)`: the files and a stats.csv row; `frame(false)`, every stats_every steps
// between: the row), the last good state kept (written as a checkpoint if the run blows up),
// checkpoints every checkpoint_every steps, the boundary work (events, flow) of every step
// before the scene's last, Ctrl-C saving the state. `checkpoint(state)` writes one and returns
// its path.
template <class System>
class TimeLoop {
 public:
  using State = typename System::State;
  TimeLoop(System& sys, const Scene& scene, bool resuming, std::size_t n, double dt, const char* noun,
           std::function<void(bool)> frame, std::function<std::string(const State&)> checkpoint,
           double warn_above = 0.15, Boundaries between = {}, bool quiet = false)
      : sys_(sys), scene_(scene), resuming_(resuming), n_(n), dt_(dt), noun_(noun), frame_(std::move(frame)),
        checkpoint_(std::move(checkpoint)), warn_above_(warn_above), between_(std::move(between)),
        quiet_(quiet || process_rank() != 0),  // the other processes run quietly
        every_(scene.output.every > 0 ? scene.output.every : std::max<std::uint64_t>(1, scene.steps / 100)) {}

  /// Steps to `last` (frames, rows, checkpoints and events on the way). status 130: interrupted
  /// by Ctrl-C, the state saved. cascade::Error when the run blows up (the last good state saved).
  LoopResult run_to(std::uint64_t last) {
    if (!started_) begin();
    g_interrupted = 0;
    // A call of one step leaves Ctrl-C to the caller's handler (Python's: KeyboardInterrupt
    // right after the step): two system calls fewer for a driver that steps one at a time.
    const bool catching = last > sys_.step_count() + 1;
    auto previous = catching ? std::signal(SIGINT, on_interrupt) : SIG_ERR;
    auto restore_handler = [&] {
      if (catching) std::signal(SIGINT, previous);
    };
    const std::uint64_t rows = scene_.output.stats_every;  // stats.csv rows between frames; 0: none
    const auto start = Clock::now();
    const std::uint64_t first = sys_.step_count();
    const std::uint64_t checkpoint_every = scene_.output.checkpoint_every;
    while (sys_.step_count() < last) {
      try {
        // Up to the next frame, checkpoint or the end, and at most kChunk steps between looks at
        // the progress bar and Ctrl-C; a system with advance() runs them with fused kick passes.
        constexpr std::uint64_t kChunk = 32;
        const std::uint64_t now = sys_.step_count();
        std::uint64_t next = std::min({last, (now / every_ + 1) * every_, now + kChunk});
        if (scene_.steps > now) next = std::min(next, scene_.steps);
        if (checkpoint_every > 0) next = std::min(next, (now / checkpoint_every + 1) * checkpoint_every);
        if (rows > 0) next = std::min(next, (now / rows + 1) * rows);
        if (between_.next) next = std::min(next, between_.next(now));
        const auto stepping = Clock::now();
        if constexpr (requires { sys_.advance(next - now, System::StepEnd::kOpen); }) {
          // A chunk's last step stays open where nothing below reads or changes it (the next
          // chunk fuses its half kick), the call's last only if the caller asked for it.
          const bool open = (next != last || leave_open_) && !due_at(next, rows, checkpoint_every).any();
          sys_.advance(next - now, open ? System::StepEnd::kOpen : System::StepEnd::kClosed);
        } else if constexpr (requires { sys_.advance(next - now); })
          sys_.advance(next - now);
        else
          for (std::uint64_t s = now; s < next; ++s) sys_.step();
        result_.in_steps += std::chrono::duration<double>(Clock::now() - stepping).count();
      } catch (const Error& e) {
        if (!quiet_) progress_->finish_line();
        restore_handler();
        // An error on one process only cannot wait for the others to write their parts.
        const bool collective = dynamic_cast<const CollectiveError*>(&e) != nullptr;
        if (process_count() > 1 && !collective) throw;
        const std::string path = save(last_good_);
        const std::string message = std::string(e.what()) + "\nthe last good state (step " +
                                    std::to_string(last_good_.step) + ") is in " + path +
                                    "; resume with --resume after fixing the scene";
        if (collective) throw CollectiveError(message);
        throw Error(message);
      }
      const std::uint64_t step = sys_.step_count();
      const Due due = due_at(step, rows, checkpoint_every);
      // One copy of the state besides the system's at any time (a large run's memory): the old
      // last good state goes before the new one is taken, and a checkpoint's state becomes it.
      const bool checkpoint_now = due.checkpoint;
      if (due.frame) {
        last_good_ = {};  // (the frame makes copies of its own; a frame that fails ends the run anyway)
        frame_(true);
        if (!checkpoint_now) last_good_ = sys_.state();
        if (between_.keep) between_.keep();
      } else if (due.row) {
        frame_(false);  // a stats.csv row only
      }
      if (checkpoint_now) {
        last_good_ = {};
        last_good_ = sys_.state();
        save(last_good_);
        if (between_.keep) between_.keep();
      }
      // Insertion and outlets after the frame and the checkpoint of this step: a run resumed
      // from that checkpoint does them first, the same way.
      if (due.event_checkpoint && !checkpoint_now) save(sys_.state());
      if (due.flow) {
        try {
          between_.at(step);
        } catch (const Error& e) {
          if (!quiet_) progress_->finish_line();
          restore_handler();
          throw Error(std::string(e.what()) + " (at step " + std::to_string(step) + ")");
        }
      }
      if (!quiet_) progress_->update(std::min(step, scene_.steps), sys_.time());
      note_progress(step, "");
      // Under mpirun every process must leave the loop at the same step (the state is gathered).
      if (process_count() > 1 ? on_any_process(g_interrupted != 0) : g_interrupted != 0) {
        if (!quiet_) progress_->finish_line();
        const std::string path = save(sys_.state());
        if (!quiet_)
          std::fprintf(stderr, "cascade run: interrupted at step %llu; state saved in %s\n",
                       static_cast<unsigned long long>(step), path.c_str());
        result_.status = 130;
        interrupted_at_ = path;
        break;
      }
    }
    restore_handler();
    result_.wall += std::chrono::duration<double>(Clock::now() - start).count();
    result_.steps_done += sys_.step_count() - first;
    LoopResult r = result_;
    result_.status = 0;  // (a later call goes on)
    return r;
  }

  /// A checkpoint of the current state now; its path.
  std::string save_now() {
    if (!started_) begin();
    return save(sys_.state());
  }
  /// The run's end: the final checkpoint.
  std::string finish() {
    if (!started_) begin();
    last_good_ = {};
    return save(sys_.state());
  }
  /// Whether run_to may leave its last step open (Simulation::leave_steps_open; systems with
  /// advance(steps, StepEnd)).
  void leave_steps_open(bool open) { leave_open_ = open; }
  /// Where the last interrupted run_to saved the state.
  [[nodiscard]] const std::string& interrupted_at() const { return interrupted_at_; }

 private:
  void begin() {
    started_ = true;
    const double ratio = dt_ / sys_.critical_time_step();
    if (ratio > warn_above_ && process_rank() == 0)
      std::fprintf(stderr, "cascade run: warning: dt is %.2f of the critical time step %.3g s (above %.2g)\n", ratio,
                   sys_.critical_time_step(), warn_above_);
    if (sys_.step_count() > scene_.steps)
      throw Error("the checkpoint is at step " + std::to_string(sys_.step_count()) + ", beyond the run's " +
                  std::to_string(scene_.steps) + " steps");
    if (!resuming_) frame_(true);
    if (!quiet_)
      std::fprintf(stderr, "cascade run: %s, %zu %s, %llu steps of %.3g s (%.2f of the critical step), %d process(es) x %d thread(s), output in %s\n",
                   scene_.source.c_str(), n_, noun_, static_cast<unsigned long long>(scene_.steps), dt_, ratio,
                   process_count(), thread_count(), scene_.output.dir.c_str());
    if constexpr (requires { sys_.step_backend(); })
      if (sys_.step_backend() && !quiet_) std::fprintf(stderr, "cascade run: steps on the GPU: %s\n", sys_.step_backend()->name());
    if (between_.at) between_.at(sys_.step_count());  // what is due where the run starts (or resumes)
    last_good_ = sys_.state();
    if (between_.keep) between_.keep();
    progress_.emplace(sys_.step_count(), scene_.steps);
  }
  // What the loop writes or changes at the end of `step`: a frame (with its stats.csv row), a
  // row alone, a checkpoint, an [[events]] checkpoint, the boundary work (events, flow).
  struct Due {
    bool frame, row, checkpoint, event_checkpoint, flow;
    [[nodiscard]] bool any() const { return frame || row || checkpoint || event_checkpoint || flow; }
  };
  [[nodiscard]] Due due_at(std::uint64_t step, std::uint64_t rows, std::uint64_t checkpoint_every) const {
    const bool frame = step % every_ == 0 || step == scene_.steps;
    return {frame, !frame && rows > 0 && step % rows == 0, checkpoint_every > 0 && step % checkpoint_every == 0,
            between_.checkpoint && between_.checkpoint(step), between_.at && step < scene_.steps};
  }
  // Every checkpoint written, then the old ones beyond [output] keep_checkpoints removed.
  std::string save(const State& state) {
    const std::string path = checkpoint_(state);
    if (process_rank() == 0 && scene_.output.keep_checkpoints > 0)
      prune_checkpoints(scene_.output.dir, scene_.output.keep_checkpoints, path);
    note_progress(sys_.step_count(), path);  // for the message should another process be lost
    return path;
  }

  System& sys_;
  const Scene& scene_;
  bool resuming_;
  std::size_t n_;
  double dt_;
  const char* noun_;
  std::function<void(bool)> frame_;
  std::function<std::string(const State&)> checkpoint_;
  double warn_above_;
  Boundaries between_;
  bool quiet_;
  std::uint64_t every_;
  bool started_ = false;
  bool leave_open_ = false;
  State last_good_{};
  std::optional<Progress> progress_;
  LoopResult result_;
  std::string interrupted_at_;
};

}  // namespace cascade::run_detail
