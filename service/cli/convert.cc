// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcw convert INPUT -o OUTPUT: between PC2, MDD, OBJ frame folders and glTF bakes.
#include <chrono>
#include <cstdio>

#include "io/file.h"
#include "service/cli/commands.h"

namespace mcw::cli {
namespace {

struct ConvertArgs {
  std::string input, output;
  InputOptions in;
  bool force = false;
  bool quiet = false;
  bool meshopt = false;
};

int RunConvert(const ConvertArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  auto reader = OpenSource(a.input, a.in, false);
  if (!reader.ok()) return Fail(reader.status());
  FrameReader& r = **reader;
  if (!a.quiet) PrintWarnings(r);  // -q: nothing but errors
  // The Alembic writer writes no Xforms: object-local positions lose their
  // parents' transforms there.
  if (!a.quiet && a.in.local && Extension(a.output) == ".abc") {
    Warn(a.output +
         ": --local positions are written without their parent transforms (the mesh sits at its "
         "local "
         "origin); leave --local out to write world-space positions");
  }
  if (!a.quiet) {
    std::printf("read %s: %s, %u frames x %u vertices, %zu faces%s\n", a.input.c_str(),
                SourceFormatName(r.info().format), r.frame_count(), r.vertex_count(),
                r.has_mesh() ? r.mesh().face_count() : size_t(0), r.has_mesh() ? "" : " (no mesh)");
  }
  WriteOptions w;
  w.overwrite = a.force;
  w.meshopt = a.meshopt;
  if (a.meshopt && Extension(a.output) != ".glb" && Extension(a.output) != ".gltf")
    return Fail(InvalidArgumentError("--meshopt is for a .glb/.gltf output"));
  Status s = WriteSequence(r, a.output, w);
  if (!s.ok()) return Fail(s);
  if (!a.quiet) {
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("wrote %s in %.3f s\n", a.output.c_str(), secs);
  }
  return 0;
}

}  // namespace

Runner AddConvertCommand(CLI::App& app) {
  auto args = std::make_shared<ConvertArgs>();
  CLI::App* cmd =
      app.add_subcommand("convert", "Convert between .pc2, .mdd, OBJ frame folders and glTF bakes");
  cmd->add_option("INPUT", args->input,
                  "A .pc2/.mdd (with its mesh), a folder of OBJ frames, a .glb/.gltf or an .abc")
      ->required();
  cmd->add_option("-o,--output", args->output,
                  "OUT.pc2, OUT.mdd (both also write OUT.obj), OUT.abc, OUT.glb, OUT.gltf (+ "
                  "OUT.bin) or OUTDIR/ for OBJ frames")
      ->required();
  args->in.Add(cmd);
  cmd->add_flag("--meshopt", args->meshopt,
                "glTF output: compress the geometry with EXT_meshopt_compression");
  cmd->add_flag("-f,--force", args->force, "Overwrite existing outputs");
  cmd->add_flag("-q,--quiet", args->quiet, "Print nothing but errors");
  return [args] { return RunConvert(*args); };
}

}  // namespace mcw::cli
