// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcw info IN.mcw: what is in a file and where its bytes go.
// mcw info IN.glb / IN.gltf: the scenes, meshes, skins and clips it holds.
#include <algorithm>
#include <cstdio>

#include "io/file.h"
#include "kernels/kernels.h"  // ListBackends: what --backends shows
#include "pipeline/mcw.h"
#include "io/alembic.h"
#include "io/alembic_plan.h"
#include "io/file.h"
#include "service/cli/commands.h"
#include "service/cli/json.h"
#include "service/cli/validators.h"

namespace mcw::cli {
namespace {

struct InfoArgs {
  std::string input;
  bool json = false, gofs = false, backends = false;
  double fps = 30;
};

// A JSON array of strings.
std::string JsonStrings(const std::vector<std::string>& v) {
  std::string out = "[";
  for (size_t i = 0; i < v.size(); ++i) out += (i ? "," : "") + JsonQuoted(v[i]);
  return out + "]";
}

// A JSON array of one object per item, each written by `fill`.
template <typename T, typename F>
std::string JsonList(const std::vector<T>& items, F fill) {
  std::string out = "[";
  for (size_t i = 0; i < items.size(); ++i) {
    JsonObject o;
    fill(items[i], o);
    out += (i ? "," : "") + o.str();
  }
  return out + "]";
}

void PrintGltfJson(const std::string& file, const GltfContents& g) {
  JsonObject j;
  j.Str("schema", "mcw.gltf/1")
      .Str("file", file)
      .Str("generator", g.generator, !g.generator.empty());
  j.Num("frame_rate", g.fps).Int("scene", g.default_scene, g.default_scene >= 0);
  j.Raw("extensions_used", JsonStrings(g.extensions_used))
      .Raw("extensions_required", JsonStrings(g.extensions_required));
  j.Raw("scene_list", JsonList(g.scenes, [](const GltfContents::Scene& x, JsonObject& o) {
          o.Str("name", x.name).Int("nodes", x.nodes);
        }));
  j.Raw("mesh_list", JsonList(g.meshes, [](const GltfContents::MeshEntry& x, JsonObject& o) {
          o.Str("name", x.name)
              .Int("primitives", x.primitives)
              .Int("vertices", x.vertices)
              .Int("morph_targets", x.morph_targets);
          o.Str("compression", x.compression, !x.compression.empty());
        }));
  j.Raw("skin_list", JsonList(g.skins, [](const GltfContents::Skin& x, JsonObject& o) {
          o.Str("name", x.name).Int("joints", x.joints);
        }));
  j.Raw("clip_list", JsonList(g.clips, [](const GltfContents::Clip& x, JsonObject& o) {
          o.Str("name", x.name)
              .Num("duration_seconds", x.duration_seconds)
              .Int("frames", x.frames)
              .Int("channels", x.channels);
        }));
  std::printf("%s\n", j.str().c_str());
}

void PrintGltfText(const std::string& file, const GltfContents& g) {
  std::printf("%s: glTF 2.0 (%s)%s%s\n", file.c_str(), g.binary ? "binary .glb" : ".gltf",
              g.generator.empty() ? "" : ", generator ", g.generator.c_str());
  auto list = [](const std::vector<std::string>& v) {
    std::string s;
    for (const std::string& x : v) s += (s.empty() ? "" : ", ") + x;
    return s.empty() ? std::string("none") : s;
  };
  std::printf("  extensions used: %s; required: %s\n", list(g.extensions_used).c_str(),
              list(g.extensions_required).c_str());
  std::printf("  %zu scene(s)", g.scenes.size());
  if (g.default_scene >= 0) std::printf(", default %d", g.default_scene);
  std::printf("\n");
  for (size_t i = 0; i < g.scenes.size(); ++i)
    std::printf("    %zu '%s': %u root node(s)\n", i, g.scenes[i].name.c_str(), g.scenes[i].nodes);
  std::printf("  %zu mesh(es)\n", g.meshes.size());
  for (size_t i = 0; i < g.meshes.size(); ++i) {
    const GltfContents::MeshEntry& m = g.meshes[i];
    std::printf("    %zu '%s': %u primitive(s), %u vertices, %u morph target(s)%s%s\n", i,
                m.name.c_str(), m.primitives, m.vertices, m.morph_targets,
                m.compression.empty() ? "" : ", ", m.compression.c_str());
  }
  std::printf("  %zu skin(s)\n", g.skins.size());
  for (size_t i = 0; i < g.skins.size(); ++i)
    std::printf("    %zu '%s': %u joints\n", i, g.skins[i].name.c_str(), g.skins[i].joints);
  std::printf("  %zu clip(s), frames at %g fps\n", g.clips.size(), g.fps);
  for (size_t i = 0; i < g.clips.size(); ++i) {
    const GltfContents::Clip& c = g.clips[i];
    std::printf("    %zu '%s': %.6g s, %u frames, %u channel(s)\n", i, c.name.c_str(),
                c.duration_seconds, c.frames, c.channels);
  }
}

int RunGltfInfo(const InfoArgs& a) {
  auto g = InspectGltf(a.input, a.fps);
  if (!g.ok()) return Fail(g.status());
  if (a.json)
    PrintGltfJson(a.input, *g);
  else
    PrintGltfText(a.input, *g);
  return 0;
}

int RunBackends(bool json) {
  const auto list = kernels::ListBackends();
  if (json) {
    std::string arr = "[";
    for (size_t i = 0; i < list.size(); ++i) {
      JsonObject o;
      o.Str("backend", BackendName(list[i].backend))
          .Bool("available", list[i].available)
          .Str("detail", list[i].detail);
      o.Int("device", list[i].device, list[i].device >= 0);
      arr += (i ? "," : "") + o.str();
    }
    JsonObject j;
    j.Str("schema", "mcw.backends/1").Raw("backends", arr + "]");
    std::printf("%s\n", j.str().c_str());
    return 0;
  }
  // OpenCL: one line per device of every platform, with the index --device takes.
  for (const auto& b : list) {
    const std::string name =
        b.device >= 0 ? std::string(BackendName(b.backend)) + " " + std::to_string(b.device)
                      : BackendName(b.backend);
    std::printf("%-9s %-13s %s\n", name.c_str(), b.available ? "available" : "not available",
                b.detail.c_str());
  }
  return 0;
}

std::string TargetText(const FileInfo& f) {
  char buf[64];
  switch (f.target) {
    case TargetKind::kKg:
      std::snprintf(buf, sizeof buf, "--kg %g", f.target_value);
      break;
    case TargetKind::kBpvf:
      std::snprintf(buf, sizeof buf, "--bpvf %g", f.target_value);
      break;
    case TargetKind::kMaxError:
      std::snprintf(buf, sizeof buf, "--max-error %g", f.target_value);
      break;
    case TargetKind::kLossless:
      std::snprintf(buf, sizeof buf, "--lossless");
      break;
  }
  return buf;
}

std::string StoredAttributesJson(const FileInfo& f) {
  JsonObject o;
  const bool uv_q = f.uvs.quantized(), n_q = f.normals.quantized();
  o.Int("uvs", f.uvs.values).Int("uv_corners", f.uvs.corners);
  o.Int("uv_bits", f.uvs.bits, uv_q).Num("uv_step", f.uvs.largest_step(), uv_q);
  o.Int("normals", f.normals.values).Int("normal_corners", f.normals.corners);
  o.Int("normal_bits", f.normals.bits, n_q).Num("normal_step", f.normals.largest_step(), n_q);
  o.Int("statements", f.statements).Int("material_libraries", f.statement_counts[0]);
  o.Int("objects", f.statement_counts[1]).Int("groups", f.statement_counts[2]);
  o.Int("materials", f.statement_counts[3]).Int("smoothing_groups", f.statement_counts[4]);
  return o.str();
}

// "lossless" or "N bits (step S, error <= S/2)" of a stored table.
std::string PrecisionText(const FileInfo::AttributeTable& t) {
  if (t.bits == 0) return "lossless (float32 bits)";
  char buf[96];
  const double step = t.largest_step();
  std::snprintf(buf, sizeof buf, "%u bits per coordinate (step <= %.3g, error <= %.3g)", t.bits,
                step, step / 2);
  return buf;
}

void PrintStoredAttributes(const FileInfo& f) {
  if (!f.has_attributes) {
    std::printf("  attributes: none stored\n");
    return;
  }
  std::printf("  attributes (%llu bytes):\n", static_cast<unsigned long long>(f.sizes.attributes));
  if (f.uvs.values > 0) {
    std::printf("    UVs      %u values, %u corners, %s\n", f.uvs.values, f.uvs.corners,
                PrecisionText(f.uvs).c_str());
  }
  if (f.normals.values > 0) {
    std::printf("    normals  %u values, %u corners, %s\n", f.normals.values, f.normals.corners,
                PrecisionText(f.normals).c_str());
  }
  const uint32_t* n = f.statement_counts;
  std::printf("    statements %u: %u mtllib, %u o, %u g, %u usemtl, %u s\n", f.statements, n[0],
              n[1], n[2], n[3], n[4]);
}

// An Alembic archive: its tree, meshes, samples and time samplings. Each
// mesh an encode would write is then opened as that encode would open it
// (faces, indices, every sample's size), so a mesh info lists but an encode
// would refuse fails info too, with the same error (exit 65), after the tree.
int RunAlembicInfo(const std::string& path) {
  StatusOr<AlembicPlan> plan = InternalError("not planned");
  auto text = DescribeAlembic(path, &plan);
  if (!text.ok()) return Fail(text.status());
  std::fputs(text->c_str(), stdout);
  if (!plan.ok()) return 0;  // the text above says why nothing would be written
  for (const AlembicOutput& o : plan->outputs) {
    InputOptions in;
    in.object = o.object;
    auto reader = OpenInput(path, in, true);
    if (!reader.ok()) return Fail(reader.status());
  }
  return 0;
}

// An Alembic source's frame times in one short line (every time is in the
// metadata of --json): the uniform step and start, or the count and range.
std::string FrameTimesText(const SourceInfo& source, const std::string& raw) {
  char buf[160];
  if (source.time_step > 0) {
    std::snprintf(buf, sizeof buf, "uniform, every %.17g s from %.17g s", source.time_step,
                  source.time_start);
  } else if (!source.frame_times.empty()) {
    std::snprintf(buf, sizeof buf, "%zu frame times, %.17g .. %.17g s", source.frame_times.size(),
                  source.frame_times.front(), source.frame_times.back());
  } else {
    return raw.substr(0, 60) +
           (raw.size() > 60 ? "... (not a valid time sampling: ignored)" : " (not valid: ignored)");
  }
  return buf;
}

int RunInfo(const InfoArgs& a) {
  if (a.backends && a.input.empty()) return RunBackends(a.json);
  if (a.input.empty()) return Fail(InvalidArgumentError("info needs an .mcw file (or --backends)"));
  const std::string ext = Extension(a.input);
  if (ext == ".glb" || ext == ".gltf") return RunGltfInfo(a);
  if (Extension(a.input) == ".abc") return RunAlembicInfo(a.input);
  auto info = ReadInfo(a.input);
  if (!info.ok()) return Fail(info.status());
  const FileInfo& f = *info;
  const PartSizes& p = f.sizes;
  const double vf = double(f.vertices) * f.frames;
  if (a.json) {
    JsonObject j;
    // schema names this object's layout; a field's meaning never changes
    // under one schema (new fields may appear). Names: docs/json.md.
    j.Str("schema", "mcw.info/1").Str("file", a.input).Int("format_version", f.format_version);
    j.Int("format_minor", f.format_minor).Str("encoder", f.encoder, !f.encoder.empty());
    j.Int("vertices", f.vertices).Int("frames", f.frames);
    j.Int("faces", f.faces)
        .Int("gof_size", f.gof_size)
        .Int("gofs", static_cast<long long>(f.gofs.size()));
    j.Str("lifting", SchemeName(f.scheme)).Int("levels", f.levels, f.levels != 0);
    j.Str("compensation", CompensationName(f.compensation))
        .Str("predictor", PredictorName(f.predictor));
    j.Str("target", TargetKindName(f.target))
        .Num("target_value", f.target_value, f.target != TargetKind::kLossless);
    j.Num("grid_step", f.grid_step).Str("source_format", SourceFormatName(f.source.format));
    j.Num("frame_rate", f.source.frame_rate, f.source.frame_rate > 0);
    j.Int("bytes", static_cast<long long>(p.total))
        .Num("bpvf", f.bpvf_total)
        .Num("bpvf_geometry", f.bpvf_geometry);
    JsonObject parts;
    parts.Int("header", p.header)
        .Int("connectivity", p.connectivity)
        .Int("key_frames", p.key_frames);
    parts.Int("labels", p.labels);
    parts.Int("displacements", p.displacements)
        .Int("coefficients", p.coefficients)
        .Int("corrections", p.corrections);
    parts.Int("gof_overhead", p.gof_overhead).Int("index", p.index).Int("attributes", p.attributes);
    j.Raw("parts", parts.str());
    j.Raw("stored_attributes", f.has_attributes ? StoredAttributesJson(f) : "null");
    JsonObject meta;
    for (const auto& [key, value] : f.metadata) meta.Str(key, value);
    j.Raw("metadata", meta.str());
    std::string gofs = "[";
    for (size_t i = 0; i < f.gofs.size(); ++i) {
      const GofInfo& g = f.gofs[i];
      JsonObject o;
      o.Int("first_frame", g.first_frame)
          .Int("frames", g.frames)
          .Int("clusters", g.clusters)
          .Int("bytes", g.bytes);
      o.Int("key_frames", g.key)
          .Int("labels", g.labels)
          .Int("displacements", g.displacements)
          .Int("coefficients", g.coefficients);
      o.Int("corrections", g.corrections);
      gofs += (i ? "," : "") + o.str();
    }
    j.Raw("gof_list", gofs + "]");
    std::printf("%s\n", j.str().c_str());
    return 0;
  }
  std::printf("%s: mcw format %u.%u, written by %s\n", a.input.c_str(), f.format_version,
              f.format_minor,
              f.encoder.empty() ? "an unrecorded encoder (no metadata chunk)" : f.encoder.c_str());
  std::printf("  %u frames x %u vertices, %u faces; source %s", f.frames, f.vertices, f.faces,
              SourceFormatName(f.source.format));
  if (f.source.frame_rate > 0) std::printf(" at %g fps", f.source.frame_rate);
  const std::string levels = f.levels == 0 ? std::string("all") : std::to_string(f.levels);
  std::printf(
      "\n  GOF %u frames (%zu GOFs), lifting (%s), levels %s, compensation %s, predictor %s\n",
      f.gof_size, f.gofs.size(), SchemeName(f.scheme), levels.c_str(),
      CompensationName(f.compensation), PredictorName(f.predictor));
  std::printf("  target %s, grid step %.6g\n", TargetText(f).c_str(), f.grid_step);
  for (const auto& [key, value] : f.metadata) {
    if (key == "encoder") continue;
    const std::string shown =
        key == "source.time_sampling" ? FrameTimesText(f.source, value) : value;
    std::printf("  %-20s %s\n", (key + ":").c_str(), shown.c_str());
  }
  auto row = [&](const char* name, uint64_t bytes) {
    std::printf("  %-14s %10llu bytes  %6.2f%%  %7.4f bpvf\n", name,
                static_cast<unsigned long long>(bytes), 100.0 * bytes / p.total, 8.0 * bytes / vf);
  };
  row("header", p.header);
  row("connectivity", p.connectivity);
  row("key frames", p.key_frames);
  row("labels", p.labels);
  row("displacements", p.displacements);
  row("coefficients", p.coefficients);
  if (p.corrections) row("corrections", p.corrections);
  row("GOF framing", p.gof_overhead);
  row("index", p.index);
  if (p.attributes) row("attributes", p.attributes);
  std::printf("  total          %10llu bytes           %7.4f bpvf (geometry %.4f)\n",
              static_cast<unsigned long long>(p.total), f.bpvf_total, f.bpvf_geometry);
  PrintStoredAttributes(f);
  if (a.gofs) {
    std::printf("  GOF  frames      clusters    bytes  coefficients\n");
    for (size_t i = 0; i < f.gofs.size(); ++i) {
      const GofInfo& g = f.gofs[i];
      std::printf("  %3zu  %5u-%-5u %8u %8llu %12llu\n", i, g.first_frame,
                  g.first_frame + g.frames - 1, g.clusters,
                  static_cast<unsigned long long>(g.bytes),
                  static_cast<unsigned long long>(g.coefficients));
    }
  }
  return 0;
}

}  // namespace

Runner AddInfoCommand(CLI::App& app) {
  auto a = std::make_shared<InfoArgs>();
  CLI::App* cmd = app.add_subcommand("info",
                                     "Show the header, GOFs and bytes per part of an .mcw file, or "
                                     "what a .glb/.gltf or an .abc holds");
  cmd->add_option("INPUT", a->input,
                  "The .mcw file, a .glb/.gltf (its scenes, meshes, skins and clips) or an Alembic "
                  ".abc (its tree)");
  cmd->add_option("--fps", a->fps, "glTF: frames per second the clips' frame counts are given at")
      ->default_val(30)
      ->check(PositiveFinite());
  cmd->add_flag("--gofs", a->gofs, "Also list every GOF");
  cmd->add_flag("--backends", a->backends,
                "List the kernel backends available here (OpenCL platform and device)");
  cmd->add_flag("--json", a->json, "Print everything as one JSON object");
  return [a] { return RunInfo(*a); };
}

}  // namespace mcw::cli
