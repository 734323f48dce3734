// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The mcw subcommands. Each Add*Command registers its options on `app` and
// returns the function that runs it after parsing (returning the exit code).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

#include "io/io.h"
#include "pipeline/mcw.h"

namespace mcw::cli {

using Runner = std::function<int()>;

Runner AddConvertCommand(CLI::App& app);
Runner AddEncodeCommand(CLI::App& app);
Runner AddDecodeCommand(CLI::App& app);
Runner AddInfoCommand(CLI::App& app);
Runner AddEvalCommand(CLI::App& app);
Runner AddBatchCommand(CLI::App& app);

// Prints "mcw: error: MESSAGE" to stderr and returns the status's exit code.
int Fail(const Status& status);
void Warn(const std::string& message);
// Prints a reader's warnings.
void PrintWarnings(const FrameReader& reader);

// Options every command that opens an input shares: --mesh, --clip, --fps, --weld.
struct InputOptions {
  std::string mesh;
  std::string clip;
  double fps = 30;
  bool weld = false;
  std::string object;           // Alembic --object PATH
  bool local = false;           // Alembic --local
  bool deforming_only = false;  // Alembic --deforming-only (no --object: static meshes skipped)
  void Add(CLI::App* cmd);
  void AddDeformingOnly(CLI::App* cmd);  // encode and batch
  OpenOptions ToOpenOptions(bool require_mesh) const;
};

// The codec options shared by encode and batch.
struct CodecArgs {
  double kg = 0, bpvf = 0, max_error = 0;
  bool lossless = false;
  uint32_t gof = 0, levels = 0, format_version = 0, attributes_bits = 0;
  std::string lifting = "4,2", backend = "highway", predictor = "spatial", compensation = "auto";
  bool no_compensation = false, no_refine = false, rdoq = false;
  double cluster_eps = 0;
  int threads = 0;
  int device = -1;                // --device N (OpenCL), -1: not given
  std::vector<std::string> meta;  // --meta KEY=VALUE, in order
  void Add(CLI::App* cmd);
  Status ToOptions(EncodeOptions* o) const;
  // The --meta pairs, checked: a key of letters, digits, '_', '-', '.' (at most
  // 64), not one the programs write themselves (encoder, created, settings,
  // format.*, source.*); a value of at most 4096 bytes.
  Status UserMetadata(std::vector<std::pair<std::string, std::string>>* out) const;
};
Status ParseBackend(const std::string& name, Backend* out);
// An encoder error in the CLI's words: the EncodeOptions field a
// validation message starts with becomes its flag ("gof must be ..." ->
// "--gof must be ..."; target_value: the flag of `target`), and a missing
// mesh says to give --mesh. Other errors are returned as they are.
Status InFlagWords(const Status& status, TargetKind target);
// An EncodeStats warning in the CLI's words, as InFlagWords ("target_value
// 8 is below ..." -> "--bpvf 8 is below ...", "target kLossless" ->
// "--lossless").
std::string WarningInFlagWords(const std::string& warning, TargetKind target);

// Opens an animation cache (an .abc with --object and --local).
StatusOr<std::unique_ptr<FrameReader>> OpenSource(const std::string& path, const InputOptions& in,
                                                  bool require_mesh);
// Opens any input: an .mcw (decoded on demand) or an animation cache.
StatusOr<std::unique_ptr<FrameReader>> OpenInput(const std::string& path, const InputOptions& in,
                                                 bool require_mesh);

// True when stderr is a terminal (progress lines go there only then).
bool StderrIsTerminal();

}  // namespace mcw::cli
