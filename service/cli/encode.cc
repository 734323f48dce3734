// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcw encode INPUT -o OUT.mcw [target] [codec options]
#include <chrono>
#include <cstdio>
#include <new>
#include <stdexcept>

#include "io/alembic.h"
#include "io/file.h"
#include "pipeline/mcw.h"
#include "service/cli/commands.h"
#include "service/cli/json.h"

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
  if (b < 1024) std::snprintf(buf, sizeof buf, "%.0f B", b);
  else if (b < 1024 * 1024) std::snprintf(buf, sizeof buf, "%.1f KiB", b / 1024);
  else if (b < 1024.0 * 1024 * 1024) std::snprintf(buf, sizeof buf, "%.1f MiB", b / (1024 * 1024));
  else std::snprintf(buf, sizeof buf, "%.2f GiB", b / (1024.0 * 1024 * 1024));
  return buf;
}

int RunEncodeOrThrow(const EncodeArgs& a);

// An Alembic archive with several deforming meshes and no --object: one
// .mcw per mesh, OUT_STEM.PATH.mcw (the object path with '/' as '_'), in
// the archive's order; the first failure stops. 0 when it does not apply
// (one deforming mesh at most: the ordinary path reads it).
int EncodeEachAlembicMesh(const EncodeArgs& a, bool* handled) {
  *handled = false;
  if (Extension(a.input) != ".abc" || !a.in.object.empty()) return 0;
  auto archive = abc::Archive::Open(a.input);
  if (!archive.ok()) return 0;  // the ordinary path reports it
  std::vector<abc::MeshEntry> meshes;
  std::vector<std::string> skipped;
  abc::ListMeshes(*archive, &meshes, &skipped);
  std::vector<std::string> deforming;
  for (const abc::MeshEntry& m : meshes)
    if (m.deforming) deforming.push_back(m.object->full_name);
  if (deforming.size() < 2) return 0;
  *handled = true;
  for (const std::string& object : deforming) {
    EncodeArgs one = a;
    one.in.object = object;
    std::string safe = object.substr(1);
    for (char& c : safe)
      if (c == '/' || c == ' ') c = '_';
    one.output = StripExtension(a.output) + "." + safe + ".mcw";
    const int rc = RunEncodeOrThrow(one);
    if (rc != 0) return rc;
  }
  return 0;
}

int RunEncodeOrThrow(const EncodeArgs& a) {
  bool each = false;
  const int each_rc = EncodeEachAlembicMesh(a, &each);
  if (each) return each_rc;
  // An .mcw under another name (-o x.pc2, a slip for decode) would pass for
  // a cache it is not: only with --force.
  if (Extension(a.output) != ".mcw" && !a.force) {
    return Fail(InvalidArgumentError(a.output + ": the output is an .mcw file but its name does not end in .mcw "
                                     "(pass --force to write it under this name)"));
  }
  EncodeOptions o;
  Status os = a.codec.ToOptions(&o);
  if (!os.ok()) return Fail(os);
  const bool progress = !a.quiet && !a.json && StderrIsTerminal();
  if (progress) {
    o.progress = [](const Progress& p) {
      const double rate = p.seconds > 0 ? p.vertex_frames_done / p.seconds : 0;
      const double eta = p.gofs_done ? p.seconds * (p.gofs_total - p.gofs_done) / p.gofs_done : 0;
      std::fprintf(stderr, "\rGOF %u/%u  %.2f M vertex-frames/s  ETA %.0f s   ", p.gofs_done, p.gofs_total, rate / 1e6, eta);
      std::fflush(stderr);
    };
  }
  auto reader = OpenInput(a.input, a.in, true);
  if (!reader.ok()) return Fail(reader.status());
  FrameReader& r = **reader;
  if (!a.quiet) PrintWarnings(r);  // -q: nothing but errors
  // The archive records the bytes it is made of and how (mcw info shows it;
  // mcw batch and mcwd keep an archive only when both still match).
  const OpenOptions open = a.in.ToOpenOptions(true);
  auto id = IdentifySource(a.input, open);
  if (!id.ok()) return Fail(id.status());
  o.metadata = SourceMetadata(*id, SettingsText(o, open), open.clip);
  Status ms = a.codec.UserMetadata(&o.metadata);
  if (!ms.ok()) return Fail(ms);
  auto st = EncodeToFile(r, a.output, o, a.force);
  if (progress) std::fprintf(stderr, "\r%60s\r", "");
  if (!st.ok()) return Fail(st.status());
  const EncodeStats& s = *st;
  if (!a.quiet)
    for (const std::string& w : s.warnings) Warn(a.input + ": " + w);
  const double raw = 12.0 * s.vertices * s.frames;
  if (a.json) {
    JsonObject j;
    j.Str("schema", "mcw.encode/1").Str("input", a.input).Str("output", a.output).Int("vertices", s.vertices);
    j.Int("frames", s.frames).Int("gofs", s.gofs).Int("bytes", static_cast<long long>(s.sizes.total));
    j.Num("ratio", raw / s.sizes.total).Num("bpvf", s.bpvf_total).Num("bpvf_geometry", s.bpvf_geometry);
    j.Num("kg_percent", s.kg_percent).Num("max_error", s.max_error).Num("mean_clusters", s.mean_clusters);
    j.Num("encode_seconds", s.seconds).Num("refine_seconds", s.refine_seconds).Str("target", TargetKindName(o.target));
    j.Num("target_value", o.target_value, o.target != TargetKind::kLossless);
    std::string warnings = "[";
    for (size_t i = 0; i < s.warnings.size(); ++i) warnings += (i ? "," : "") + JsonQuoted(s.warnings[i]);
    j.Raw("warnings", warnings + "]");
    JsonObject parts;
    parts.Int("header", s.sizes.header).Int("connectivity", s.sizes.connectivity).Int("key_frames", s.sizes.key_frames);
    parts.Int("labels", s.sizes.labels);
    parts.Int("displacements", s.sizes.displacements).Int("coefficients", s.sizes.coefficients);
    parts.Int("corrections", s.sizes.corrections).Int("gof_overhead", s.sizes.gof_overhead).Int("index", s.sizes.index);
    j.Raw("parts", parts.str());
    std::printf("%s\n", j.str().c_str());
  } else if (!a.quiet) {
    std::printf("encoded %s -> %s\n", a.input.c_str(), a.output.c_str());
    std::printf("  %u frames x %u vertices, %u GOFs, %.1f clusters per GOF\n", s.frames, s.vertices, s.gofs, s.mean_clusters);
    std::printf("  size %s (raw %s, %.1fx): %.3f bpvf total, %.3f geometry\n", HumanBytes(s.sizes.total).c_str(),
                HumanBytes(raw).c_str(), raw / s.sizes.total, s.bpvf_total, s.bpvf_geometry);
    std::printf("  KG %.4f %%, max error %.6g\n", s.kg_percent, s.max_error);
    std::printf("  time %.3f s (%.2f M vertex-frames/s)\n", s.seconds, s.vertices * double(s.frames) / s.seconds / 1e6);
  }
  return 0;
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
  cmd->add_option("INPUT", a->input, "A .pc2/.mdd (with its mesh), a folder of OBJ frames, a .glb/.gltf or an .abc")->required();
  cmd->add_option("-o,--output", a->output, "The .mcw to write")->required();
  a->in.Add(cmd);
  a->codec.Add(cmd);
  cmd->add_flag("--json", a->json, "Print the result as one JSON object");
  cmd->add_flag("-f,--force", a->force, "Overwrite an existing output; allow a name not ending in .mcw");
  cmd->add_flag("-q,--quiet", a->quiet, "Print nothing but errors");
  return [a] { return RunEncode(*a); };
}

}  // namespace mcw::cli
