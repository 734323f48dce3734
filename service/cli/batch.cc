// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcw batch: many inputs to --out DIR in one parallel graph, sharded for job
// arrays (Slurm, Kubernetes Indexed Jobs), idempotent and interruptible.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>

#include "io/alembic_plan.h"
#include "io/file.h"
#include "pipeline/mcw.h"
#include "service/cli/commands.h"
#include "service/cli/json.h"
#include "service/cli/progress.h"

namespace mcw::cli {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnStopSignal(int) { g_stop.store(true); }

struct BatchArgs {
  std::vector<std::string> inputs;
  std::string files_from, out, shard, report;
  uint32_t shard_count = 0;
  InputOptions in;
  CodecArgs codec;
  bool force = false, quiet = false;
};

// "I/N" from the option, else the scheduler's environment.
Status ResolveShard(const BatchArgs& a, uint32_t* index, uint32_t* count) {
  auto parse_u = [](const char* s, uint32_t* v) {
    if (!s || !*s) return false;
    char* end = nullptr;
    const unsigned long x = std::strtoul(s, &end, 10);
    if (*end || x > 0xffffffffu) return false;
    *v = static_cast<uint32_t>(x);
    return true;
  };
  *index = 0;
  *count = 1;
  if (!a.shard.empty()) {
    const size_t slash = a.shard.find('/');
    if (slash == std::string::npos || !parse_u(a.shard.substr(0, slash).c_str(), index) ||
        !parse_u(a.shard.substr(slash + 1).c_str(), count)) {
      return InvalidArgumentError("--shard must be I/N, e.g. 0/4");
    }
  } else if (const char* id = std::getenv("SLURM_ARRAY_TASK_ID")) {
    uint32_t task = 0, min = 0;
    if (!parse_u(id, &task) || !parse_u(std::getenv("SLURM_ARRAY_TASK_COUNT"), count)) {
      return InvalidArgumentError(
          "SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is missing or bad");
    }
    if (const char* m = std::getenv("SLURM_ARRAY_TASK_MIN")) parse_u(m, &min);
    if (task < min) return InvalidArgumentError("SLURM_ARRAY_TASK_ID below SLURM_ARRAY_TASK_MIN");
    *index = task - min;
  } else if (const char* jc = std::getenv("JOB_COMPLETION_INDEX")) {
    uint32_t n = a.shard_count;
    if (!n && !parse_u(std::getenv("MCW_SHARD_COUNT"), &n)) {
      return InvalidArgumentError(
          "JOB_COMPLETION_INDEX is set: give the job's completions with --shard-count N "
          "(or MCW_SHARD_COUNT)");
    }
    if (!parse_u(jc, index)) return InvalidArgumentError("JOB_COMPLETION_INDEX is not a number");
    *count = n;
  }
  if (*count == 0 || *index >= *count) {
    return InvalidArgumentError("shard " + std::to_string(*index) + "/" + std::to_string(*count) +
                                " is out of range");
  }
  return Status::Ok();
}

Status ReadList(std::istream& in, std::vector<std::string>* out) {
  std::string line;
  while (std::getline(in, line)) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t'))
      line.pop_back();
    size_t b = line.find_first_not_of(" \t");
    if (b == std::string::npos || line[b] == '#') continue;
    out->push_back(line.substr(b));
  }
  return Status::Ok();
}

// NAME of NAME.pc2 / NAME.glb / a folder NAME/.
std::string OutputName(const std::string& input) {
  std::string base = BaseName(input);
  if (!IsDirectory(input)) base = BaseName(StripExtension(input));
  return base + ".mcw";
}

// The outputs of an input: NAME.mcw, or, for an Alembic archive (and no
// --object), what PlanAlembic says: NAME.MESH.mcw of each mesh when there
// are several (named as mcw encode names them), its object path as the
// open options' clip. `error`: nothing can be planned (the input is then
// recorded with it, not encoded); `notes`: the meshes skipped.
struct Planned {
  std::string output;
  OpenOptions open;
};
struct InputPlan {
  std::vector<Planned> outputs;
  Status error = Status::Ok();
  std::vector<std::string> notes;
};
InputPlan PlanOutputs(const std::string& input, const std::string& out, const OpenOptions& open,
                      bool deforming_only) {
  const std::string name = OutputName(input);
  if (Extension(input) != ".abc" || !open.clip.empty())
    return {{Planned{JoinPath(out, name), open}}, Status::Ok(), {}};
  InputPlan plan;
  auto abc = PlanAlembic(input, deforming_only);
  if (!abc.ok()) {
    plan.outputs.push_back(Planned{JoinPath(out, name), open});
    plan.error = abc.status();
    return plan;
  }
  for (const AlembicOutput& o : abc->outputs) {
    Planned p{JoinPath(out, o.name.empty() ? name : StripExtension(name) + "." + o.name + ".mcw"),
              open};
    p.open.clip = o.object;
    plan.outputs.push_back(p);
  }
  plan.notes = abc->notes;
  return plan;
}

const char* Outcome(StatusCode c) {
  switch (c) {
    case StatusCode::kOk:
      return "done";
    case StatusCode::kUnavailable:
    case StatusCode::kIoError:
      return "failed";  // transient: a rerun may succeed
    default:
      return "bad";
  }
}

int RunBatch(BatchArgs a) {
  std::vector<std::string> inputs = a.inputs;
  if (!a.files_from.empty()) {
    if (a.files_from == "-") {
      ReadList(std::cin, &inputs).IgnoreError();
    } else {
      std::ifstream f(a.files_from);
      if (!f) return Fail(BadInputError(a.files_from + ": cannot read the input list"));
      ReadList(f, &inputs).IgnoreError();
    }
  } else if (inputs.empty() && !::isatty(0)) {
    ReadList(std::cin, &inputs).IgnoreError();
  }
  if (inputs.empty())
    return Fail(
        InvalidArgumentError("no inputs (give them as arguments, --files-from LIST or on stdin)"));
  std::sort(inputs.begin(), inputs.end());
  inputs.erase(std::unique(inputs.begin(), inputs.end()), inputs.end());
  uint32_t shard = 0, shards = 1;
  Status ss = ResolveShard(a, &shard, &shards);
  if (!ss.ok()) return Fail(ss);
  EncodeOptions options;
  Status os = a.codec.ToOptions(&options);
  if (!os.ok()) return Fail(os);
  if (!IsDirectory(a.out))
    return Fail(InvalidArgumentError(a.out + ": --out must be an existing folder"));

  // Two inputs of one name would write one output, perhaps from two shards
  // that never meet: the whole list is checked, so every shard fails alike.
  const OpenOptions base_open = a.in.ToOpenOptions(true);
  std::vector<InputPlan> plans;
  std::map<std::string, std::string> names;
  for (const std::string& input : inputs) {
    plans.push_back(PlanOutputs(input, a.out, base_open, a.in.deforming_only));
    for (const Planned& p : plans.back().outputs) {
      auto [pos, fresh] = names.emplace(p.output, input);
      if (!fresh) {
        return Fail(BadInputError("the input list names " + pos->second + " and " + input +
                                  ", which would both write " + pos->first +
                                  ": give them distinct names (or run them apart)"));
      }
    }
  }
  // This shard's share of the sorted list: every N-th input from I (all the
  // outputs of one input in the same shard).
  std::vector<std::pair<std::string, std::string>> user_meta;
  Status ms = a.codec.UserMetadata(&user_meta);
  if (!ms.ok()) return Fail(ms);
  std::vector<BatchItem> items;
  std::vector<std::string> item_settings;  // the settings line each item's archive records
  std::vector<Status> item_errors;         // why an item cannot be planned (not encoded then)
  for (size_t i = shard; i < inputs.size(); i += shards) {
    if (!a.quiet)
      for (const std::string& note : plans[i].notes) Warn(note);
    for (const Planned& p : plans[i].outputs) {
      BatchItem it;
      it.input = inputs[i];
      it.output = p.output;
      it.open = p.open;
      const std::string settings = SettingsText(options, p.open);
      // The archive records the bytes it is made of (read when the graph
      // opens the input) and the settings.
      it.more_metadata = [input = it.input, open = p.open, settings,
                          user_meta](std::vector<std::pair<std::string, std::string>>* m) {
        MCW_ASSIGN_OR_RETURN(SourceIdentity id, IdentifySource(input, open));
        const auto pairs = SourceMetadata(id, settings, open.clip);
        m->insert(m->end(), pairs.begin(), pairs.end());
        m->insert(m->end(), user_meta.begin(), user_meta.end());
        return Status::Ok();
      };
      items.push_back(it);
      item_settings.push_back(settings);
      item_errors.push_back(plans[i].error);
    }
  }

  FILE* report = nullptr;
  if (!a.report.empty()) {
    report = std::fopen(a.report.c_str(), "a");
    if (!report)
      return Fail(IoError(a.report + ": cannot open the report: " + ErrnoMessage(errno)));
  }
  std::mutex mu;
  size_t done = 0, skipped = 0, bad = 0, failed = 0;  // done counts the redone too
  // Files of this shard finished (kept, done, bad or failed) on one line.
  ProgressLine progress(!a.quiet && StderrIsTerminal());
  size_t finished = 0;
  auto record = [&](const BatchItem& it, const char* outcome, const Status& s,
                    const EncodeStats* st, const std::string& redo_reason = std::string()) {
    std::lock_guard<std::mutex> lock(mu);
    progress.Clear();
    JsonObject j;
    j.Str("schema", "mcw.batch/1")
        .Str("input", it.input)
        .Str("output", it.output)
        .Str("status", outcome);
    j.Int("exit_code", ExitCodeFor(s.code())).Str("code", StatusCodeName(s.code()), !s.ok());
    j.Str("message", s.ToString(), !s.ok()).Str("replaced", redo_reason, !redo_reason.empty());
    j.Int("bytes", st ? static_cast<long long>(st->sizes.total) : 0, st)
        .Num("bpvf", st ? st->bpvf_total : 0, st);
    j.Num("kg_percent", st ? st->kg_percent : 0, st).Num("max_error", st ? st->max_error : 0, st);
    j.Num("encode_seconds", st ? st->seconds : 0, st);
    if (report) {
      const std::string line = j.str() + "\n";
      std::fwrite(line.data(), 1, line.size(), report);
      std::fflush(report);
    }
    if (std::string(outcome) == "cancelled") {
      std::fprintf(stderr, "mcw: cancelled: %s (stopped by a signal; run again to finish)\n",
                   it.input.c_str());
    } else if (!s.ok()) {
      std::fprintf(stderr, "mcw: %s: %s\n", outcome, s.ToString().c_str());
    } else if (!a.quiet) {
      if (st)
        for (const std::string& w : st->warnings)
          std::fprintf(stderr, "mcw: warning: %s: %s\n", it.input.c_str(),
                       WarningInFlagWords(w, options.target).c_str());
      if (!redo_reason.empty()) std::printf("replacing %s\n", redo_reason.c_str());
      std::printf("%s: %s -> %s\n", outcome, it.input.c_str(), it.output.c_str());
      std::fflush(stdout);
    }
    ++finished;
    progress.Show("file", finished, items.size(), double(finished), "files/s");
  };

  // Idempotence: an output is kept only when it verifies (every chunk's
  // CRC) and records this input's bytes and these settings; a truncated,
  // corrupt, stale or other-settings output is redone (written beside it,
  // renamed over it once complete), and the report says why.
  std::vector<BatchItem> todo;
  std::vector<std::string> why_redo;
  for (size_t k = 0; k < items.size(); ++k) {
    BatchItem it = items[k];
    const std::string& settings = item_settings[k];
    if (!item_errors[k].ok()) {
      ++(Outcome(item_errors[k].code()) == std::string("bad") ? bad : failed);
      record(it, Outcome(item_errors[k].code()), item_errors[k], nullptr);
      continue;
    }
    if (!PathExists(it.output) || a.force) {
      todo.push_back(it);
      why_redo.emplace_back();
      continue;
    }
    auto id = IdentifySource(it.input, it.open);
    if (!id.ok()) {
      ++(Outcome(id.status().code()) == std::string("bad") ? bad : failed);
      record(it, Outcome(id.status().code()), id.status(), nullptr);
      continue;
    }
    auto info = ReadInfo(it.output);
    Status keep = info.ok() ? MatchesSource(*info, *id, settings) : info.status();
    if (keep.ok()) {
      ++skipped;
      record(it, "skipped", Status::Ok(), nullptr);
      continue;
    }
    it.overwrite = true;
    // The identity was just read to compare: record it rather than read the
    // input again when the graph opens it.
    it.metadata = SourceMetadata(*id, settings, it.open.clip);
    it.metadata.insert(it.metadata.end(), user_meta.begin(), user_meta.end());
    it.more_metadata = nullptr;
    why_redo.push_back(info.ok() ? it.output + ": " + keep.message() : keep.ToString());
    todo.push_back(it);
  }

  struct sigaction sa = {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  options.cancel = &g_stop;
  EncodeBatch(todo, options, {.overwrite = a.force}, [&](size_t i, const BatchResult& r) {
    const char* outcome = Outcome(r.status.code());
    if (r.status.code() == StatusCode::kUnavailable && g_stop.load()) outcome = "cancelled";
    {
      std::lock_guard<std::mutex> lock(mu);
      if (r.status.ok())
        ++done;
      else if (std::string(outcome) == "bad")
        ++bad;
      else
        ++failed;
    }
    record(todo[i], r.status.ok() && !why_redo[i].empty() ? "redone" : outcome,
           InFlagWords(r.status, options.target), r.status.ok() ? &r.stats : nullptr, why_redo[i]);
  });
  if (report) std::fclose(report);
  progress.Clear();
  if (!a.quiet) {
    std::printf(
        "batch shard %u/%u: %zu inputs, %zu done, %zu skipped (already done), %zu bad, %zu "
        "failed%s\n",
        shard, shards, items.size(), done, skipped, bad, failed,
        g_stop.load() ? " (stopped by a signal)" : "");
  }
  if (failed) return 75;
  if (bad) return 65;
  return 0;
}

}  // namespace

Runner AddBatchCommand(CLI::App& app) {
  auto a = std::make_shared<BatchArgs>();
  CLI::App* cmd =
      app.add_subcommand("batch", "Encode many inputs into a folder, sharded for job arrays");
  cmd->add_option("INPUTS", a->inputs,
                  "Inputs (.pc2/.mdd with NAME.obj beside, OBJ frame folders, .glb/.gltf, .abc: "
                  "NAME.MESH.mcw of each mesh when it has several, a static one as one frame)");
  cmd->add_option("--files-from", a->files_from,
                  "Read the inputs from LIST, one per line ('-' = stdin)");
  cmd->add_option("--out", a->out, "Existing folder for the outputs (NAME.mcw)")->required();
  cmd->add_option("--shard", a->shard,
                  "Take share I of N of the sorted inputs (default: from SLURM_ARRAY_TASK_ID / "
                  "SLURM_ARRAY_TASK_COUNT, or JOB_COMPLETION_INDEX with --shard-count)");
  cmd->add_option("--shard-count", a->shard_count,
                  "Number of shards when the index comes from JOB_COMPLETION_INDEX");
  cmd->add_option("--report", a->report, "Append one JSON line per input to FILE");
  a->in.Add(cmd);
  a->in.AddDeformingOnly(cmd);
  a->codec.Add(cmd);
  cmd->add_flag("-f,--force", a->force, "Redo inputs whose output exists");
  cmd->add_flag("-q,--quiet", a->quiet, "Print nothing but errors");
  return [a] { return RunBatch(*a); };
}

}  // namespace mcw::cli
