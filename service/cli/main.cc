// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcw: the command-line tool. Usage errors exit 2; other failures exit with
// the code of their Status (65 bad input, 74 I/O error, 75 temporary).
#include <cstdio>
#include <vector>

#include <unistd.h>

#include "io/alembic.h"
#include "io/file.h"
#include "pipeline/heap.h"
#include "pipeline/mcw.h"
#include "service/cli/commands.h"
#include "service/cli/validators.h"

namespace mcw::cli {

int Fail(const Status& status) {
  std::fprintf(stderr, "mcw: error: %s\n", status.ToString().c_str());
  return ExitCodeFor(status.code());
}

void Warn(const std::string& message) {
  std::fprintf(stderr, "mcw: warning: %s\n", message.c_str());
}

void PrintWarnings(const FrameReader& reader) {
  for (const std::string& w : reader.warnings()) Warn(w);
}

void InputOptions::Add(CLI::App* cmd) {
  cmd->add_option("--mesh", mesh,
                  "OBJ mesh giving the faces of a .pc2/.mdd (default: NAME.obj beside it)");
  cmd->add_option("--clip", clip,
                  "glTF: animation clip to bake (default: the first); encode: 'all' = every clip, "
                  "one OUT.CLIP.mcw each");
  cmd->add_option("--fps", fps, "glTF: frames per second of the bake")
      ->default_val(30)
      ->check(PositiveFinite());
  cmd->add_flag("--weld", weld,
                "glTF: merge vertices whose whole trajectory is bit-identical (seam duplicates)");
  cmd->add_option("--object", object,
                  "Alembic: full path of the mesh to read (default: the only deforming mesh; "
                  "encode, batch: every mesh, NAME.MESH.mcw each when there are several)");
  cmd->add_flag(
      "--local", local,
      "Alembic: keep positions object-local (default: world space, parent Xforms applied)");
}

void InputOptions::AddDeformingOnly(CLI::App* cmd) {
  cmd->add_flag("--deforming-only", deforming_only,
                "Alembic without --object: archive the deforming meshes only (default: the "
                "static ones too, one frame each)");
}

OpenOptions InputOptions::ToOpenOptions(bool require_mesh) const {
  OpenOptions o;
  o.mesh_path = mesh;
  o.require_mesh = require_mesh;
  o.clip = clip;
  o.fps = fps;
  o.weld = weld;
  if (!object.empty()) o.clip = object;  // an Alembic mesh's path is its clip name
  return o;
}

StatusOr<std::unique_ptr<FrameReader>> OpenSource(const std::string& path, const InputOptions& in,
                                                  bool require_mesh) {
  const OpenOptions o = in.ToOpenOptions(require_mesh);
  if (Extension(path) == ".abc") return OpenAlembic(path, o, AlembicOptions{in.object, in.local});
  return OpenSequence(path, o);
}

StatusOr<std::unique_ptr<FrameReader>> OpenInput(const std::string& path, const InputOptions& in,
                                                 bool require_mesh) {
  if (LooksLikeMcw(path)) return OpenMcw(path);
  return OpenSource(path, in, require_mesh);
}

bool StderrIsTerminal() { return ::isatty(2) == 1; }

}  // namespace mcw::cli

int main(int argc, char** argv) {
  using namespace mcw::cli;
  mcw::KeepBuffersAllocated();
  CLI::App app{"mcw: compression of animated mesh sequences (vertex caches)", "mcw"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("mcw ") + mcw::Version());
  std::vector<std::pair<CLI::App*, Runner>> commands;
  auto add = [&](Runner r) { commands.emplace_back(app.get_subcommands({}).back(), std::move(r)); };
  add(AddEncodeCommand(app));
  add(AddDecodeCommand(app));
  add(AddInfoCommand(app));
  add(AddEvalCommand(app));
  add(AddBatchCommand(app));
  add(AddConvertCommand(app));
  // A word where the command goes that names none: said so (CLI11 would
  // say only that a subcommand is required).
  if (argc > 1 && argv[1][0] != '-') {
    std::string names;
    bool known = false;
    for (const auto& [sub, run] : commands) {
      known = known || sub->get_name() == argv[1];
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (!known) {
      std::fprintf(stderr, "mcw: error: unknown command '%s' (the commands: %s; see mcw --help)\n",
                   argv[1], names.c_str());
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  for (auto& [sub, run] : commands) {
    if (sub->parsed()) return run();
  }
  return 2;
}
