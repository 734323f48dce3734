// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Whole-sequence encoding, the public entry points (mcw.h): one streaming
// pass for statistics and the grid (enc_plan.cc), then GOF after GOF
// through the flow graph (enc_graph.cc), each needing its frames plus the
// next GOF's key frame, written in order (enc_writer.cc). Memory holds a
// bounded number of GOFs, whatever the sequence length. Here: the output
// sinks (memory, file, callback) and the calls of mcw.h that use them.
#include <memory>
#include <utility>
#include <vector>

#include "io/file.h"
#include "pipeline/encoder.h"

namespace mcw {

StatusOr<EncodeStats> Encode(FrameReader& input, OutputSink& sink, const EncodeOptions& options) {
  EncodeJob job;
  job.input = &input;
  job.options = options;
  job.sink = &sink;
  std::vector<EncodeJob*> jobs{&job};
  EncodeFiles(jobs);
  if (!job.status.ok()) return job.status;
  return job.stats;
}

namespace {

class VectorSink final : public OutputSink {
 public:
  Status Write(const uint8_t* p, size_t n) override {
    bytes.insert(bytes.end(), p, p + n);
    written_ += n;
    return Status::Ok();
  }
  std::vector<uint8_t> bytes;
};

class FileSink final : public OutputSink {
 public:
  explicit FileSink(AtomicFile f) : file(std::move(f)) {}
  Status Write(const uint8_t* p, size_t n) override {
    written_ += n;
    return file.Write(p, n);
  }
  AtomicFile file;
};

}  // namespace

StatusOr<EncodeStats> EncodeToFile(FrameReader& input, const std::string& path,
                                   const EncodeOptions& options,
                                   const OutputOptions& output_options) {
  MCW_ASSIGN_OR_RETURN(AtomicFile f, AtomicFile::Create(path, output_options.overwrite));
  FileSink sink(std::move(f));
  MCW_ASSIGN_OR_RETURN(EncodeStats st, Encode(input, sink, options));
  MCW_RETURN_IF_ERROR(sink.file.Commit());
  return st;
}

void EncodeBatch(const std::vector<BatchItem>& items, const EncodeOptions& options,
                 const OutputOptions& output_options,
                 const std::function<void(size_t, const BatchResult&)>& on_done) {
  struct Item {
    EncodeJob job;
    std::unique_ptr<FrameReader> reader;
    std::unique_ptr<FileSink> sink;
  };
  std::vector<std::unique_ptr<Item>> all(items.size());
  std::vector<EncodeJob*> jobs;
  for (size_t i = 0; i < items.size(); ++i) {
    all[i] = std::make_unique<Item>();
    Item& it = *all[i];
    it.job.options = options;
    it.job.open = [&, i](EncodeJob& job) -> Status {
      Item& me = *all[i];
      OpenOptions oo = items[i].open;
      oo.require_mesh = true;
      MCW_ASSIGN_OR_RETURN(me.reader, OpenSequence(items[i].input, oo));
      job.options.metadata.insert(job.options.metadata.end(), items[i].metadata.begin(),
                                  items[i].metadata.end());
      if (items[i].more_metadata)
        MCW_RETURN_IF_ERROR(items[i].more_metadata(&job.options.metadata));
      MCW_ASSIGN_OR_RETURN(
          AtomicFile f,
          AtomicFile::Create(items[i].output, output_options.overwrite || items[i].overwrite));
      me.sink = std::make_unique<FileSink>(std::move(f));
      job.input = me.reader.get();
      job.sink = me.sink.get();
      return Status::Ok();
    };
    it.job.commit = [&, i](EncodeJob&) { return all[i]->sink->file.Commit(); };
    it.job.settle = [&, i](EncodeJob& job) {
      Item& me = *all[i];
      me.sink.reset();  // an uncommitted temporary is removed here
      me.reader.reset();
      on_done(i, BatchResult{job.status, job.stats});
    };
    jobs.push_back(&it.job);
  }
  EncodeFiles(jobs);
}

StatusOr<EncodeStats> EncodeToCallback(FrameReader& input, const EncodeOptions& options,
                                       const std::function<Status(const uint8_t*, size_t)>& write) {
  class CallbackSink final : public OutputSink {
   public:
    explicit CallbackSink(const std::function<Status(const uint8_t*, size_t)>& w) : w_(w) {}
    Status Write(const uint8_t* p, size_t n) override {
      written_ += n;
      return w_(p, n);
    }

   private:
    const std::function<Status(const uint8_t*, size_t)>& w_;
  };
  CallbackSink sink(write);
  return Encode(input, sink, options);
}

StatusOr<std::vector<uint8_t>> EncodeToMemory(FrameReader& input, const EncodeOptions& options,
                                              EncodeStats* stats) {
  VectorSink sink;
  MCW_ASSIGN_OR_RETURN(EncodeStats st, Encode(input, sink, options));
  if (stats) *stats = st;
  return std::move(sink.bytes);
}

}  // namespace mcw
