// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The encoder's options: their range check and the settings line that
// names the ones shaping a file's bytes (see mcw.h).
#include <cmath>
#include <cstdio>
#include <string>

#include "io/file.h"
#include "pipeline/format/container.h"
#include "pipeline/enc_plan.h"
#include "pipeline/gof.h"
#include "pipeline/mcw.h"

namespace mcw {

Status ValidateEncodeOptions(const EncodeOptions& o) {
  if (o.gof != 0 && (o.gof < 4 || o.gof > kMaxGofSize))
    return InvalidArgumentError("gof must be in 4..256 (or 0: the default)");
  if (o.levels > kMaxLevels) return InvalidArgumentError("levels must be in 0..8");
  if (o.format_version > kMcwFormatVersion)
    return InvalidArgumentError("format_version must be 0, 1 or 2");
  if (o.format_version == 1 && o.compensation == Compensation::kAffine)
    return InvalidArgumentError("compensation kAffine needs format_version 2");
  if (o.attributes_bits > kMaxAttributeBits)
    return InvalidArgumentError("attributes_bits must be in 0..24");
  if (o.rdoq && o.target != TargetKind::kKg)
    return InvalidArgumentError("rdoq applies to kg targets only");
  // One value per key (docs/format.md 5.2); the encoder's own keys are its own.
  for (size_t i = 0; i < o.metadata.size(); ++i) {
    const std::string& key = o.metadata[i].first;
    if (key == "encoder" || key == "source.frame_rate" || key == "source.start_frame") {
      return InvalidArgumentError("metadata key '" + key + "' is written by the encoder itself");
    }
    for (size_t j = 0; j < i; ++j)
      if (o.metadata[j].first == key)
        return InvalidArgumentError("metadata key '" + key + "' is given twice");
  }
  switch (o.target) {
    case TargetKind::kKg:
      if (!(o.target_value > 0) || o.target_value > 100)
        return InvalidArgumentError("target_value must be in (0, 100] for a kg target");
      break;
    case TargetKind::kBpvf:
      if (!(o.target_value > 0) || o.target_value > 1000)
        return InvalidArgumentError("target_value must be in (0, 1000] for a bpvf target");
      break;
    case TargetKind::kMaxError:
      if (!(o.target_value > 0) || !std::isfinite(o.target_value))
        return InvalidArgumentError("target_value must be > 0 and finite for a max-error target");
      break;
    case TargetKind::kLossless:
      break;
  }
  return Status::Ok();
}

std::string SettingsText(const EncodeOptions& o, const OpenOptions& open) {
  char buf[512];
  std::snprintf(
      buf, sizeof buf,
      "target=%s:%.17g gof=%u lifting=%s levels=%u compensation=%s predictor=%s cluster_eps=%.17g "
      "refine=%d fps=%.17g weld=%d",
      TargetKindName(o.target), o.target == TargetKind::kLossless ? 0.0 : o.target_value,
      o.gof ? o.gof : kDefaultGof, SchemeName(o.scheme), o.levels, CompensationName(o.compensation),
      PredictorName(o.predictor), o.cluster_eps, o.refine_clusters ? 1 : 0, open.fps,
      open.weld ? 1 : 0);
  // Quantized attributes only: the default (lossless) leaves the line as it
  // was before attributes were stored, so archives made then still match.
  std::string attributes;
  if (o.attributes_bits != 0) attributes = " attributes_bits=" + std::to_string(o.attributes_bits);
  if (o.rdoq) attributes += " rdoq=1";  // likewise: off leaves the line as it was
  // Names last, quoted: they may hold spaces.
  // The mesh by its name only: its bytes are in the source identity, and
  // the same mesh reached by another path (./x.obj, /abs/x.obj, a daemon's
  // working folder) is the same setting.
  return std::string(buf) + attributes + " clip=\"" + open.clip + "\" mesh=\"" +
         BaseName(open.mesh_path) + "\"";
}

}  // namespace mcw
