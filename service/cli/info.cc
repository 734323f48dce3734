// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcw info IN.mcw: what is in a file and where its bytes go.
#include <cstdio>

#include "pipeline/mcw.h"
#include "io/alembic.h"
#include "io/file.h"
#include "service/cli/commands.h"
#include "service/cli/json.h"

namespace mcw::cli {
namespace {

struct InfoArgs {
  std::string input;
  bool json = false, gofs = false, backends = false;
};

int RunBackends(bool json) {
  const auto list = kernels::ListBackends();
  if (json) {
    std::string arr = "[";
    for (size_t i = 0; i < list.size(); ++i) {
      JsonObject o;
      o.Str("backend", kernels::BackendName(list[i].backend)).Bool("available", list[i].available).Str("detail", list[i].detail);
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
        b.device >= 0 ? std::string(kernels::BackendName(b.backend)) + " " + std::to_string(b.device) : kernels::BackendName(b.backend);
    std::printf("%-9s %-13s %s\n", name.c_str(), b.available ? "available" : "not available", b.detail.c_str());
  }
  return 0;
}

std::string TargetText(const FileInfo& f) {
  char buf[64];
  switch (f.target) {
    case TargetKind::kKg: std::snprintf(buf, sizeof buf, "--kg %g", f.target_value); break;
    case TargetKind::kBpvf: std::snprintf(buf, sizeof buf, "--bpvf %g", f.target_value); break;
    case TargetKind::kMaxError: std::snprintf(buf, sizeof buf, "--max-error %g", f.target_value); break;
    case TargetKind::kLossless: std::snprintf(buf, sizeof buf, "--lossless"); break;
  }
  return buf;
}

// An Alembic archive: its tree, meshes, samples and time samplings.
int RunAlembicInfo(const std::string& path) {
  auto text = DescribeAlembic(path);
  if (!text.ok()) return Fail(text.status());
  std::fputs(text->c_str(), stdout);
  return 0;
}

int RunInfo(const InfoArgs& a) {
  if (a.backends && a.input.empty()) return RunBackends(a.json);
  if (a.input.empty()) return Fail(InvalidArgumentError("info needs an .mcw file (or --backends)"));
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
    j.Int("faces", f.faces).Int("gof_size", f.gof_size).Int("gofs", static_cast<long long>(f.gofs.size()));
    j.Str("lifting", kernels::SchemeName(f.scheme)).Int("levels", f.levels, f.levels != 0);
    j.Str("compensation", CompensationName(f.compensation)).Str("predictor", PredictorName(f.predictor));
    j.Str("target", TargetKindName(f.target)).Num("target_value", f.target_value, f.target != TargetKind::kLossless);
    j.Num("grid_step", f.grid_step).Str("source_format", SourceFormatName(f.source.format));
    j.Num("frame_rate", f.source.frame_rate, f.source.frame_rate > 0);
    j.Int("bytes", static_cast<long long>(p.total)).Num("bpvf", f.bpvf_total).Num("bpvf_geometry", f.bpvf_geometry);
    JsonObject parts;
    parts.Int("header", p.header).Int("connectivity", p.connectivity).Int("key_frames", p.key_frames);
    parts.Int("labels", p.labels);
    parts.Int("displacements", p.displacements).Int("coefficients", p.coefficients).Int("corrections", p.corrections);
    parts.Int("gof_overhead", p.gof_overhead).Int("index", p.index);
    j.Raw("parts", parts.str());
    JsonObject meta;
    for (const auto& [key, value] : f.metadata) meta.Str(key, value);
    j.Raw("metadata", meta.str());
    std::string gofs = "[";
    for (size_t i = 0; i < f.gofs.size(); ++i) {
      const GofInfo& g = f.gofs[i];
      JsonObject o;
      o.Int("first_frame", g.first_frame).Int("frames", g.frames).Int("clusters", g.clusters).Int("bytes", g.bytes);
      o.Int("key_frames", g.key).Int("labels", g.labels).Int("displacements", g.displacements).Int("coefficients", g.coefficients);
      o.Int("corrections", g.corrections);
      gofs += (i ? "," : "") + o.str();
    }
    j.Raw("gof_list", gofs + "]");
    std::printf("%s\n", j.str().c_str());
    return 0;
  }
  std::printf("%s: mcw format %u.%u, written by %s\n", a.input.c_str(), f.format_version, f.format_minor,
              f.encoder.empty() ? "an unrecorded encoder (no metadata chunk)" : f.encoder.c_str());
  std::printf("  %u frames x %u vertices, %u faces; source %s", f.frames, f.vertices, f.faces, SourceFormatName(f.source.format));
  if (f.source.frame_rate > 0) std::printf(" at %g fps", f.source.frame_rate);
  const std::string levels = f.levels == 0 ? std::string("all") : std::to_string(f.levels);
  std::printf("\n  GOF %u frames (%zu GOFs), lifting (%s), levels %s, compensation %s, predictor %s\n", f.gof_size,
              f.gofs.size(), kernels::SchemeName(f.scheme), levels.c_str(), CompensationName(f.compensation),
              PredictorName(f.predictor));
  std::printf("  target %s, grid step %.6g\n", TargetText(f).c_str(), f.grid_step);
  for (const auto& [key, value] : f.metadata)
    if (key != "encoder") std::printf("  %-20s %s\n", (key + ":").c_str(), value.c_str());
  auto row = [&](const char* name, uint64_t bytes) {
    std::printf("  %-14s %10llu bytes  %6.2f%%  %7.4f bpvf\n", name, static_cast<unsigned long long>(bytes),
                100.0 * bytes / p.total, 8.0 * bytes / vf);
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
  std::printf("  total          %10llu bytes           %7.4f bpvf (geometry %.4f)\n",
              static_cast<unsigned long long>(p.total), f.bpvf_total, f.bpvf_geometry);
  if (a.gofs) {
    std::printf("  GOF  frames      clusters    bytes  coefficients\n");
    for (size_t i = 0; i < f.gofs.size(); ++i) {
      const GofInfo& g = f.gofs[i];
      std::printf("  %3zu  %5u-%-5u %8u %8llu %12llu\n", i, g.first_frame, g.first_frame + g.frames - 1, g.clusters,
                  static_cast<unsigned long long>(g.bytes), static_cast<unsigned long long>(g.coefficients));
    }
  }
  return 0;
}

}  // namespace

Runner AddInfoCommand(CLI::App& app) {
  auto a = std::make_shared<InfoArgs>();
  CLI::App* cmd = app.add_subcommand("info", "Show the header, GOFs and bytes per part of an .mcw file (or the tree of an .abc)");
  cmd->add_option("INPUT", a->input, "The .mcw file (or an Alembic .abc)");
  cmd->add_flag("--gofs", a->gofs, "Also list every GOF");
  cmd->add_flag("--backends", a->backends, "List the kernel backends available here (OpenCL platform and device)");
  cmd->add_flag("--json", a->json, "Print everything as one JSON object");
  return [a] { return RunInfo(*a); };
}

}  // namespace mcw::cli
