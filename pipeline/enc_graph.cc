// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The encoder's oneTBB flow graph (see encoder.h): one named body per node,
//
//   GofSource -> limiter -> GofEncoder -> sequencer -> GofWriter
//   (serial)     (in flight)  (parallel)   (file order)  (serial)
//
// and the GraphState they share. The writer's every message frees a place at
// the limiter, so memory holds a bounded number of GOFs whatever the input.
#include <atomic>
#include <memory>
#include <mutex>
#include <vector>

#include "pipeline/enc_plan.h"
#include "pipeline/enc_writer.h"
#include "pipeline/encoder.h"
#include "pipeline/pool.h"

#include <tbb/flow_graph.h>
#include <tbb/task_arena.h>

namespace mcw {
namespace {

// A GOF travelling through the graph.
struct GofItem {
  size_t seq = 0;  // global order: file after file, GOF after GOF
  size_t job = 0;
  uint32_t gof = 0;
  std::shared_ptr<std::vector<float>> frames;
  std::shared_ptr<StatusOr<GofOutput>> result;
};

// What the nodes share: the jobs, each one's plan and writer (made by the
// source, used by the encoder and the writer), the frames of GOFs in flight
// and their count. A job settles once (EncodeJob::settle), done or failed;
// the source and the writer may settle jobs at the same time, so settling is
// serialized.
class GraphState {
 public:
  explicit GraphState(std::vector<EncodeJob*>& jobs_in)
      : jobs(jobs_in), plans(jobs_in.size()), writers(jobs_in.size()) {}

  // Job j fails with `s`, unless it is done or failed already; it then settles.
  void Fail(size_t j, const Status& s) {
    bool now = false;
    {
      std::lock_guard<std::mutex> lock(settle_mutex_);
      if (!jobs[j]->done) {
        jobs[j]->status = s;
        jobs[j]->done = true;
        now = true;
      }
    }
    if (now) Settle(j);
  }

  // Job j's last byte is written and committed; it settles.
  void Succeed(size_t j) {
    {
      std::lock_guard<std::mutex> lock(settle_mutex_);
      jobs[j]->done = true;
    }
    Settle(j);
  }

  // A GOF past the limiter (counted until the writer is done with it), and
  // the most counted at once.
  void CountIn() {
    const uint32_t now = ++flying_;
    uint32_t prev = peak_.load();
    while (now > prev && !peak_.compare_exchange_weak(prev, now)) {
    }
  }
  void CountOut() { --flying_; }
  uint32_t peak() const { return peak_.load(); }

  std::vector<EncodeJob*>& jobs;
  std::vector<std::unique_ptr<FilePlan>> plans;
  std::vector<std::unique_ptr<FileWriter>> writers;
  // The frames of GOFs in flight, reused (no zeroing or page faults per GOF).
  Pool<std::vector<float>> frame_buffers;

 private:
  void Settle(size_t j) {
    std::lock_guard<std::mutex> lock(settle_mutex_);
    if (jobs[j]->settle) jobs[j]->settle(*jobs[j]);
  }

  std::mutex settle_mutex_;
  std::atomic<uint32_t> flying_{0}, peak_{0};
};

// The source node's body (serial): opens and plans each file when it
// reaches it, then reads its GOFs in order, one per call. A GOF whose frames
// could not be read carries the error. Stops after the last file, or when a
// job's cancel flag is set (that job and every later one fail "cancelled").
// oneTBB keeps one copy of the body and calls it from one thread at a time,
// so the cursor lives here.
class GofSource {
 public:
  explicit GofSource(GraphState& state) : state_(&state) {}

  GofItem operator()(tbb::flow_control& fc) {
    while (job_ < state_->jobs.size()) {
      if (Cancelled()) {
        FailTheRest(UnavailableError("cancelled"));
        break;
      }
      OpenAndPlan();
      if (FileDone()) {
        NextFile();
        continue;
      }
      return ReadNextGof();
    }
    fc.stop();
    return {};
  }

 private:
  bool Cancelled() const {
    const EncodeJob& job = *state_->jobs[job_];
    return job.options.cancel && job.options.cancel->load();
  }

  void FailTheRest(const Status& s) {
    for (size_t j = job_; j < state_->jobs.size(); ++j) state_->Fail(j, s);
  }

  // The current job's open hook, then its plan and writer (once; a job that
  // failed is left as it is).
  void OpenAndPlan() {
    EncodeJob& job = *state_->jobs[job_];
    if (state_->plans[job_] || job.done) return;
    if (job.open) {
      Status os = job.open(job);
      if (!os.ok()) return state_->Fail(job_, os);
    }
    auto plan = PlanFileWithinBound(*job.input, &job.options);
    if (!plan.ok()) return state_->Fail(job_, plan.status());
    state_->plans[job_] = std::move(*plan);
    state_->writers[job_] = std::make_unique<FileWriter>(*state_->plans[job_], job);
  }

  // The current job failed or has had all its GOFs read.
  bool FileDone() const {
    return state_->jobs[job_]->done || gof_ >= state_->plans[job_]->header.config.gof_count();
  }

  void NextFile() {
    ++job_;
    gof_ = 0;
  }

  // The current GOF's frames and the next GOF's key frame (unless it is the
  // last), into a pooled buffer.
  GofItem ReadNextGof() {
    EncodeJob& job = *state_->jobs[job_];
    const CodecConfig& cfg = state_->plans[job_]->header.config;
    GofItem item;
    item.seq = seq_++;
    item.job = job_;
    item.gof = gof_;
    const uint32_t n = cfg.gof_frames(gof_) + (gof_ + 1 < cfg.gof_count() ? 1 : 0);
    item.frames = std::make_shared<std::vector<float>>(state_->frame_buffers.Get());
    item.frames->resize(size_t(n) * cfg.lanes());
    Status rs = job.input->ReadFrames(cfg.gof_first(gof_), n, item.frames->data());
    if (!rs.ok()) item.result = std::make_shared<StatusOr<GofOutput>>(rs);
    ++gof_;
    return item;
  }

  GraphState* state_;
  size_t job_ = 0;    // the file being read
  uint32_t gof_ = 0;  // its next GOF
  size_t seq_ = 0;    // the next GofItem::seq
};

// The GOF encoder node's body (parallel, any number of calls at once): codes
// a GOF whose frames were read, unless its job has failed meanwhile, and
// gives the frames back to the pool. A pure function of the GOF and its
// plan (EncodeGofOf): the bytes do not depend on the thread or the order.
class GofEncoder {
 public:
  explicit GofEncoder(GraphState& state) : state_(&state) {}

  GofItem operator()(GofItem item) const {
    state_->CountIn();
    if (!item.result) item.result = std::make_shared<StatusOr<GofOutput>>(Code(item));
    if (item.frames) state_->frame_buffers.Put(std::move(*item.frames));
    item.frames.reset();
    return item;
  }

 private:
  StatusOr<GofOutput> Code(const GofItem& item) const {
    const EncodeJob& job = *state_->jobs[item.job];
    if (job.done) return UnavailableError("skipped after an earlier error");
    return EncodeGofOf(*state_->plans[item.job], item.gof, *item.frames, job.options);
  }

  GraphState* state_;
};

// The writer node's body (serial, GOFs in file order behind the
// sequencer): writes the GOFs of jobs that have not failed; after a file's
// last GOF, finishes and commits the file and settles its job. An error
// fails the job (its later GOFs are then passed over).
class GofWriter {
 public:
  explicit GofWriter(GraphState& state) : state_(&state) {}

  tbb::flow::continue_msg operator()(const GofItem& item) const {
    if (!state_->jobs[item.job]->done) {
      const Status s = Write(item);
      if (!s.ok()) state_->Fail(item.job, s);
    }
    state_->CountOut();
    return tbb::flow::continue_msg();
  }

 private:
  Status Write(const GofItem& item) const {
    MCW_RETURN_IF_ERROR(item.result->status());
    FileWriter& writer = *state_->writers[item.job];
    if (item.gof == 0) MCW_RETURN_IF_ERROR(writer.Begin());
    MCW_RETURN_IF_ERROR(writer.Add(item.gof, item.result->value()));
    const bool last = item.gof + 1 == state_->plans[item.job]->header.config.gof_count();
    return last ? FinishFile(item.job) : Status::Ok();
  }

  Status FinishFile(size_t j) const {
    EncodeJob& job = *state_->jobs[j];
    MCW_RETURN_IF_ERROR(state_->writers[j]->Finish());
    if (job.commit) MCW_RETURN_IF_ERROR(job.commit(job));
    job.stats.peak_gofs_in_flight = state_->peak();
    state_->Succeed(j);
    state_->plans[j].reset();  // the plan holds the topology: free it now
    return Status::Ok();
  }

  GraphState* state_;
};

// The graph over `state`'s jobs, with at most `in_flight` GOFs between the
// limiter and the writer; returns when every GOF has been written or passed
// over.
void RunGraph(GraphState& state, size_t in_flight) {
  tbb::flow::graph g;
  tbb::flow::input_node<GofItem> source(g, GofSource(state));
  tbb::flow::limiter_node<GofItem> limiter(g, in_flight);
  tbb::flow::function_node<GofItem, GofItem> encode(g, tbb::flow::unlimited, GofEncoder(state));
  tbb::flow::sequencer_node<GofItem> order(g, [](const GofItem& item) { return item.seq; });
  tbb::flow::function_node<GofItem, tbb::flow::continue_msg> write(g, tbb::flow::serial,
                                                                   GofWriter(state));
  tbb::flow::make_edge(source, limiter);
  tbb::flow::make_edge(limiter, encode);
  tbb::flow::make_edge(encode, order);
  tbb::flow::make_edge(order, write);
  tbb::flow::make_edge(write, limiter.decrementer());
  source.activate();
  g.wait_for_all();
}

}  // namespace

void EncodeFiles(std::vector<EncodeJob*>& jobs) {
  if (jobs.empty()) return;
  const EncodeOptions& first = jobs[0]->options;
  const int threads = first.threads > 0 ? first.threads : tbb::this_task_arena::max_concurrency();
  const size_t in_flight =
      first.max_gofs_in_flight ? first.max_gofs_in_flight : size_t(2 * threads);
  GraphState state(jobs);
  tbb::task_arena arena(threads);
  arena.execute([&] { RunGraph(state, in_flight); });
  // A job the graph stopped before (cancelled) settles as such.
  for (size_t j = 0; j < jobs.size(); ++j)
    if (!jobs[j]->done) state.Fail(j, UnavailableError("cancelled"));
}

}  // namespace mcw
