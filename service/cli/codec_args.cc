// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The codec options shared by mcw encode and mcw batch.
#include <cctype>
#include <cstring>

#include "pipeline/mcw.h"
#include "service/cli/commands.h"
#include "service/cli/validators.h"

namespace mcw::cli {

void CodecArgs::Add(CLI::App* cmd) {
  cmd->add_option("--kg", kg, "Target KG error in percent (default 0.5)")->check(PositiveFinite());
  cmd->add_option("--bpvf", bpvf, "Target size in bits per vertex per frame (whole file)")
      ->check(PositiveFinite());
  cmd->add_option("--max-error", max_error, "Largest allowed vertex error (input units)")
      ->check(PositiveFinite());
  cmd->add_flag("--lossless", lossless, "Decode bit-identical to the input");
  cmd->add_option("--gof", gof, "Frames per group of frames, 4..256 (default 64)");
  cmd->add_option("--lifting", lifting, "Lifting scheme: 2,0 | 2,2 | 4,2 (default 4,2)");
  cmd->add_option("--levels", levels, "Lifting levels (default: as many as the GOF allows)");
  cmd->add_option("--predictor", predictor,
                  "Coefficient coding: spatial (default) | none (the paper's)");
  cmd->add_option("--compensation", compensation,
                  "Geometry compensation: auto (default: per GOF, where it saves bits) | "
                  "translation (alias on: every GOF, the paper) | "
                  "affine (every GOF, blended affine motion; format version 2) | off");
  cmd->add_flag("--no-compensation", no_compensation, "Same as --compensation off");
  cmd->add_option("--format-version", format_version,
                  "Format version to write: 1 (readers of version 1 read it) | 2 (also lets "
                  "--compensation auto pick "
                  "affine GOFs); default: the lowest the settings need");
  cmd->add_option("--cluster-eps", cluster_eps,
                  "Clustering threshold, squared grid units (default: from the mesh)");
  cmd->add_flag("--no-refine", no_refine, "Skip the Ceres refinement of the clusters");
  cmd->add_flag("--rdoq", rdoq,
                "Rate-distortion optimised quantization for --kg targets: fewer bits, more "
                "encode time (off by default)");
  cmd->add_option("--attributes-bits", attributes_bits,
                  "Store the mesh's UVs and normals quantized to N bits per coordinate, 1..24 "
                  "(default 0: lossless)")
      ->check(CLI::Range(0, 24));
  cmd->add_option("--backend", backend, "Kernel backend: highway (default) | scalar | opencl");
  cmd->add_option("--device", device,
                  "OpenCL device index, as mcw info --backends lists them (default 0)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--threads", threads, "Worker threads (default: all cores)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--meta", meta,
                  "KEY=VALUE to record in the file's metadata (repeatable), e.g. shot=sq010_sh0200")
      ->allow_extra_args(false);  // one KEY=VALUE per --meta: what follows is not taken
}

Status CodecArgs::ToOptions(EncodeOptions* o) const {
  const int targets = (kg > 0) + (bpvf > 0) + (max_error > 0) + (lossless ? 1 : 0);
  if (targets > 1) return InvalidArgumentError("give one of --kg, --bpvf, --max-error, --lossless");
  if (bpvf > 0) {
    o->target = TargetKind::kBpvf;
    o->target_value = bpvf;
  } else if (max_error > 0) {
    o->target = TargetKind::kMaxError;
    o->target_value = max_error;
  } else if (lossless) {
    o->target = TargetKind::kLossless;
    o->target_value = 0;
  } else {
    o->target = TargetKind::kKg;
    o->target_value = kg > 0 ? kg : 0.5;
  }
  if (lifting == "2,0")
    o->scheme = Scheme::k20;
  else if (lifting == "2,2")
    o->scheme = Scheme::k22;
  else if (lifting == "4,2")
    o->scheme = Scheme::k42;
  else
    return InvalidArgumentError("--lifting must be 2,0, 2,2 or 4,2");
  if (predictor == "none")
    o->predictor = Predictor::kNone;
  else if (predictor == "spatial")
    o->predictor = Predictor::kSpatial;
  else
    return InvalidArgumentError("--predictor must be none or spatial");
  if (no_compensation || compensation == "off")
    o->compensation = Compensation::kOff;
  else if (compensation == "on" || compensation == "translation")
    o->compensation = Compensation::kOn;
  else if (compensation == "auto")
    o->compensation = Compensation::kAuto;
  else if (compensation == "affine")
    o->compensation = Compensation::kAffine;
  else
    return InvalidArgumentError("--compensation must be auto, translation (or on), affine or off");
  MCW_RETURN_IF_ERROR(ParseBackend(backend, &o->backend));
  if (device >= 0 && o->backend != Backend::kOpenCL)
    return InvalidArgumentError("--device picks an OpenCL device: give it with --backend opencl");
  o->device = device;
  o->gof = gof;
  o->levels = levels;
  if (format_version > 2) return InvalidArgumentError("--format-version must be 1 or 2");
  o->format_version = static_cast<uint16_t>(format_version);
  o->attributes_bits = attributes_bits;
  o->refine_clusters = !no_refine;
  o->rdoq = rdoq;
  o->cluster_eps = cluster_eps;
  o->threads = threads;
  return InFlagWords(ValidateEncodeOptions(*o), o->target);
}

namespace {

// An encoder message in the CLI's words (InFlagWords, WarningInFlagWords):
// the EncodeOptions field it starts with becomes its flag, and the library
// words it holds (a missing mesh, a lossless target) the CLI's.
std::string FlagWords(std::string m, TargetKind target) {
  const std::string target_flag = std::string("--") + TargetKindName(target);
  const std::pair<const char*, std::string> kFlags[] = {
      {"gof ", "--gof "},
      {"levels ", "--levels "},
      {"format_version ", "--format-version "},
      {"attributes_bits ", "--attributes-bits "},
      {"rdoq applies to kg targets only", "--rdoq applies to --kg targets only"},
      {"compensation kAffine needs format_version 2",
       "--compensation affine needs --format-version 2"},
      {"target_value ", target_flag + " "}};
  for (const auto& [field, flag] : kFlags) {
    if (m.rfind(field, 0) == 0) {
      m = flag + m.substr(std::strlen(field));
      break;
    }
  }
  const std::pair<std::string, std::string> kWords[] = {
      {" (OpenOptions::mesh_path)", ": give --mesh MESH.obj"}, {"target kLossless", "--lossless"}};
  for (const auto& [words, flag] : kWords)
    if (const size_t at = m.find(words); at != std::string::npos) m.replace(at, words.size(), flag);
  return m;
}

}  // namespace

Status InFlagWords(const Status& status, TargetKind target) {
  if (status.code() != StatusCode::kInvalidArgument) return status;
  return Status(status.code(), FlagWords(status.message(), target));
}

std::string WarningInFlagWords(const std::string& warning, TargetKind target) {
  return FlagWords(warning, target);
}

Status CodecArgs::UserMetadata(std::vector<std::pair<std::string, std::string>>* out) const {
  for (const std::string& m : meta) {
    const size_t eq = m.find('=');
    const std::string key = m.substr(0, eq),
                      value = eq == std::string::npos ? std::string() : m.substr(eq + 1);
    if (eq == std::string::npos || key.empty() || key.size() > 64) {
      return InvalidArgumentError("--meta " + m +
                                  ": give KEY=VALUE with a key of 1 to 64 characters");
    }
    for (char c : key) {
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.') {
        return InvalidArgumentError("--meta " + m + ": a key is letters, digits, '_', '-' and '.'");
      }
    }
    if (key == "encoder" || key == "created" || key == "settings" || key.rfind("format.", 0) == 0 ||
        key.rfind("source.", 0) == 0) {
      return InvalidArgumentError("--meta " + m + ": '" + key + "' is written by mcw itself");
    }
    if (value.size() > 4096)
      return InvalidArgumentError("--meta " + key + ": the value is longer than 4096 bytes");
    for (const auto& [k, v] : *out)
      if (k == key)
        return InvalidArgumentError("--meta " + key + ": given twice (a key has one value)");
    out->emplace_back(key, value);
  }
  return Status::Ok();
}

Status ParseBackend(const std::string& name, Backend* out) {
  for (Backend b : {Backend::kScalar, Backend::kHighway, Backend::kOpenCL}) {
    if (name == BackendName(b)) {
      *out = b;
      return Status::Ok();
    }
  }
  return InvalidArgumentError("--backend must be scalar, highway or opencl");
}

}  // namespace mcw::cli
