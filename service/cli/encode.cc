// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcw encode INPUT -o OUT.mcw [target] [codec options]
// mcw encode IN.glb --clip all -o OUT.mcw: OUT.CLIP.mcw for every clip.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <new>
#include <stdexcept>

#include "io/alembic_plan.h"
#include "io/file.h"
#include "pipeline/mcw.h"
#include "service/cli/commands.h"
#include "service/cli/json.h"
#include "service/cli/progress.h"

namespace mcw::cli {
namespace {

struct EncodeArgs {
  std::string input, output;
  InputOptions in;
  CodecArgs codec;
  bool json = false, force = false, quiet = false;
};

std::string HumanBytes(double b) {
  char buf[32];
  if (b < 1024)
    std::snprintf(buf, sizeof buf, "%.0f B", b);
  else if (b < 1024 * 1024)
    std::snprintf(buf, sizeof buf, "%.1f KiB", b / 1024);
  else if (b < 1024.0 * 1024 * 1024)
    std::snprintf(buf, sizeof buf, "%.1f MiB", b / (1024 * 1024));
  else
    std::snprintf(buf, sizeof buf, "%.2f GiB", b / (1024.0 * 1024 * 1024));
  return buf;
}

// `planned`: an Alembic output PlanAlembic gave (not planned again).
int RunEncodeOrThrow(const EncodeArgs& a, bool planned = false);

// An Alembic archive with no --object: what PlanAlembic says, each output
// encoded as if its mesh were named with --object, OUT_STEM.MESH.mcw when
// there are several (the one output: the -o name), in the archive's order;
// each mesh skipped is noted. Every output is tried; the exit code is the
// first failure's. 0 when it does not apply (not an .abc, or --object).
int EncodeEachAlembicMesh(const EncodeArgs& a, bool* handled) {
  *handled = false;
  if (Extension(a.input) != ".abc" || !a.in.object.empty()) return 0;
  *handled = true;
  auto plan = PlanAlembic(a.input, a.in.deforming_only);
  if (!plan.ok()) return Fail(plan.status());
  if (!a.quiet)
    for (const std::string& note : plan->notes) Warn(note);
  int rc = 0;
  for (const AlembicOutput& o : plan->outputs) {
    EncodeArgs one = a;
    one.in.object = o.object;
    if (!o.name.empty()) one.output = StripExtension(a.output) + "." + o.name + ".mcw";
    const int r = RunEncodeOrThrow(one, true);
    if (rc == 0) rc = r;
  }
  return rc;
}

// One clip of a glTF to encode: its position, its name and the .mcw it goes to.
struct ClipTarget {
  int index = 0;
  std::string name;
  std::string output;
  bool named = true;  // asked for by name (--clip NAME or all): recorded as source.clip
};

// One encode of `in` (the clip `clip` of a glTF, when given) to `output`.
int EncodeOne(const EncodeArgs& a, const InputOptions& in, const std::string& output,
              const ClipTarget* clip) {
  EncodeOptions o;
  Status os = a.codec.ToOptions(&o);
  if (!os.ok()) return Fail(os);
  auto progress = std::make_shared<ProgressLine>(!a.quiet && !a.json && StderrIsTerminal());
  if (progress->enabled()) {
    o.progress = [progress](const Progress& p) {
      progress->Show("GOF", p.gofs_done, p.gofs_total, double(p.vertex_frames_done),
                     "M vertex-frames/s", 1e6);
    };
  }
  OpenOptions open = in.ToOpenOptions(true);
  if (clip) {
    open.clip_index = clip->index;
    if (clip->named) open.clip = clip->name;  // settings and source.clip name the clip baked
  }
  auto reader = clip ? OpenSequence(a.input, open) : OpenInput(a.input, in, true);
  if (!reader.ok()) return Fail(reader.status());
  FrameReader& r = **reader;
  if (!a.quiet) PrintWarnings(r);  // -q: nothing but errors
  const size_t warned = r.warnings().size();
  // The archive records the bytes it is made of and how (mcw info shows it;
  // mcw batch and mcwd keep an archive only when both still match).
  auto id = IdentifySource(a.input, open);
  if (!id.ok()) return Fail(id.status());
  o.metadata = SourceMetadata(*id, SettingsText(o, open), open.clip);
  Status ms = a.codec.UserMetadata(&o.metadata);
  if (!ms.ok()) return Fail(ms);
  auto st = EncodeToFile(r, output, o, {.overwrite = a.force});
  progress->Clear();
  if (!st.ok()) return Fail(InFlagWords(st.status(), o.target));
  const EncodeStats& s = *st;
  if (!a.quiet) {
    // What the reader found while the frames streamed (e.g. an OBJ frame
    // whose attributes differ from the first's), then the encoder's own.
    for (size_t i = warned; i < r.warnings().size(); ++i) Warn(r.warnings()[i]);
    for (const std::string& w : s.warnings) Warn(a.input + ": " + WarningInFlagWords(w, o.target));
  }
  const double raw = 12.0 * s.vertices * s.frames;
  if (a.json) {
    JsonObject j;
    j.Str("schema", "mcw.encode/1").Str("input", a.input).Str("output", output);
    // "clip": the glTF clip, or the Alembic mesh path (as META source.clip and mcwd's report).
    j.Str("clip", clip ? clip->name : in.object, clip || !in.object.empty());
    j.Int("vertices", s.vertices);
    j.Int("frames", s.frames)
        .Int("gofs", s.gofs)
        .Int("bytes", static_cast<long long>(s.sizes.total));
    j.Num("ratio", raw / s.sizes.total)
        .Num("bpvf", s.bpvf_total)
        .Num("bpvf_geometry", s.bpvf_geometry);
    j.Num("kg_percent", s.kg_percent)
        .Num("max_error", s.max_error)
        .Num("mean_clusters", s.mean_clusters);
    j.Num("encode_seconds", s.seconds)
        .Num("refine_seconds", s.refine_seconds)
        .Str("target", TargetKindName(o.target));
    j.Num("target_value", o.target_value, o.target != TargetKind::kLossless);
    std::string warnings = "[";
    for (size_t i = 0; i < s.warnings.size(); ++i)
      warnings += (i ? "," : "") + JsonQuoted(WarningInFlagWords(s.warnings[i], o.target));
    j.Raw("warnings", warnings + "]");
    JsonObject parts;
    parts.Int("header", s.sizes.header)
        .Int("connectivity", s.sizes.connectivity)
        .Int("key_frames", s.sizes.key_frames);
    parts.Int("labels", s.sizes.labels);
    parts.Int("displacements", s.sizes.displacements).Int("coefficients", s.sizes.coefficients);
    parts.Int("corrections", s.sizes.corrections)
        .Int("gof_overhead", s.sizes.gof_overhead)
        .Int("index", s.sizes.index);
    parts.Int("attributes", s.sizes.attributes);
    j.Raw("parts", parts.str());
    std::printf("%s\n", j.str().c_str());
  } else if (!a.quiet) {
    if (clip)
      std::printf("encoded %s (clip '%s') -> %s\n", a.input.c_str(), clip->name.c_str(),
                  output.c_str());
    else if (!in.object.empty())
      std::printf("encoded %s (mesh '%s') -> %s\n", a.input.c_str(), in.object.c_str(),
                  output.c_str());
    else
      std::printf("encoded %s -> %s\n", a.input.c_str(), output.c_str());
    std::printf("  %u frames x %u vertices, %u GOFs, %.1f clusters per GOF\n", s.frames, s.vertices,
                s.gofs, s.mean_clusters);
    std::printf("  size %s (raw %s, %.1fx): %.3f bpvf total, %.3f geometry\n",
                HumanBytes(s.sizes.total).c_str(), HumanBytes(raw).c_str(), raw / s.sizes.total,
                s.bpvf_total, s.bpvf_geometry);
    std::printf("  KG %.4f %%, max error %.6g\n", s.kg_percent, s.max_error);
    std::printf("  time %.3f s (%.2f M vertex-frames/s)\n", s.seconds,
                s.vertices * double(s.frames) / s.seconds / 1e6);
  }
  return 0;
}

// The clips of a glTF input to encode and where each goes: with --clip all,
// every clip, the clip at position i into OUT.CLIP.mcw (OUT = the -o name
// without .mcw; CLIP = ClipFileName, with ".i" added where two clips would
// share a name); with --clip NAME or none, the one clip asked for (the
// first by default) into the -o name. Not a glTF, or no clip: empty.
StatusOr<std::vector<ClipTarget>> ClipTargets(const EncodeArgs& a) {
  const std::string ext = Extension(a.input);
  std::vector<ClipTarget> out;
  if (ext != ".glb" && ext != ".gltf") {
    if (a.in.clip == "all")
      return InvalidArgumentError(a.input + ": --clip all is for a .glb/.gltf input");
    return out;
  }
  MCW_ASSIGN_OR_RETURN(GltfContents g, InspectGltf(a.input, a.in.fps));
  if (a.in.clip != "all") {
    for (size_t i = 0; i < g.clips.size(); ++i) {
      if (a.in.clip.empty() || g.clips[i].name == a.in.clip) {
        out.push_back({int(i), g.clips[i].name, a.output, !a.in.clip.empty()});
        break;
      }
    }
    return out;  // a name not there: the open says so, listing the clips
  }
  if (g.clips.empty()) return BadInputError(a.input + ": --clip all: the file has no animations");
  const std::string stem = Extension(a.output) == ".mcw" ? StripExtension(a.output) : a.output;
  std::vector<std::string> names;
  for (size_t i = 0; i < g.clips.size(); ++i) {
    std::string name = ClipFileName(g.clips[i].name, i);
    if (std::find(names.begin(), names.end(), name) != names.end()) name += "." + std::to_string(i);
    names.push_back(name);
    out.push_back({int(i), g.clips[i].name, stem + "." + name + ".mcw", true});
  }
  return out;
}

int RunEncodeOrThrow(const EncodeArgs& a, bool planned) {
  bool each = false;
  const int each_rc = planned ? 0 : EncodeEachAlembicMesh(a, &each);
  if (each) return each_rc;
  // An .mcw under another name (-o x.pc2, a slip for decode) would pass for
  // a cache it is not: only with --force.
  if (Extension(a.output) != ".mcw" && !a.force) {
    return Fail(
        InvalidArgumentError(a.output +
                             ": the output is an .mcw file but its name does not end in .mcw "
                             "(pass --force to write it under this name)"));
  }
  auto targets = ClipTargets(a);
  if (!targets.ok()) return Fail(targets.status());
  if (targets->empty()) return EncodeOne(a, a.in, a.output, nullptr);
  // Every clip is encoded even after one fails; the exit code is the first failure's.
  int rc = 0;
  for (const ClipTarget& t : *targets) {
    const int r = EncodeOne(a, a.in, t.output, &t);
    if (rc == 0) rc = r;
  }
  return rc;
}

// Out of memory is an error like any other: one line, and the stack unwound
// so that no temporary output is left behind.
int RunEncode(const EncodeArgs& a) {
  try {
    return RunEncodeOrThrow(a);
  } catch (const std::bad_alloc&) {
    return Fail(IoError(a.input + ": out of memory while encoding"));
  } catch (const std::length_error&) {
    return Fail(IoError(a.input + ": out of memory while encoding (a buffer too large)"));
  }
}

}  // namespace

Runner AddEncodeCommand(CLI::App& app) {
  auto a = std::make_shared<EncodeArgs>();
  CLI::App* cmd = app.add_subcommand("encode", "Compress a sequence into an .mcw file");
  cmd->add_option("INPUT", a->input,
                  "A .pc2/.mdd (with its mesh), a folder of OBJ frames, a .glb/.gltf or an .abc")
      ->required();
  cmd->add_option("-o,--output", a->output, "The .mcw to write")->required();
  a->in.Add(cmd);
  a->in.AddDeformingOnly(cmd);
  a->codec.Add(cmd);
  cmd->add_flag("--json", a->json, "Print the result as one JSON object");
  cmd->add_flag("-f,--force", a->force,
                "Overwrite an existing output; allow a name not ending in .mcw");
  cmd->add_flag("-q,--quiet", a->quiet, "Print nothing but errors");
  return [a] { return RunEncode(*a); };
}

}  // namespace mcw::cli
