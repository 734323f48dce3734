// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The plan of one file (see enc_plan.h): one streaming pass for statistics
// and the grid, the rate calibration of a --bpvf target, and the bytes
// before the first GOF (signature, header, connectivity, metadata, ATTR).
#include "pipeline/enc_plan.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "pipeline/entropy/attributes.h"
#include "pipeline/entropy/connectivity.h"
#include "pipeline/rate/enc_rate.h"
#include "pipeline/kernel_enums.h"
#include "pipeline/model/cluster.h"

#include <tbb/parallel_invoke.h>

namespace mcw {
namespace {

// Nine significant digits: these come from float fields.
std::string Decimal(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// The file's metadata: the encoder, the source's timing where it gives one
// (HEAD has it too, in binary; here it reads without the spec), then what
// the caller adds.
Metadata FileMetadata(const EncodeOptions& options, const SourceInfo& source,
                      bool with_attributes) {
  Metadata m = {{"encoder", std::string("mcw ") + Version()}};
  // An ATTR chunk makes the file format 1.1; without one it stays 1.0 (no
  // key). A caller's own "format.minor" (a test of a later minor) stands.
  const bool minor_given = std::any_of(options.metadata.begin(), options.metadata.end(),
                                       [](const auto& kv) { return kv.first == "format.minor"; });
  if (with_attributes && !minor_given)
    m.emplace_back("format.minor", std::to_string(kAttributesFormatMinor));
  // (A start frame of 0 is left out: it is what a reader assumes, and the
  // chunk's size takes part in a --bpvf encode's budget, so every byte
  // added here moves the bytes of such files.)
  double start = 0;
  if (source.format == SourceFormat::kPc2) start = source.pc2_start_frame;
  if (source.format == SourceFormat::kMdd && !source.mdd_times.empty())
    start = source.mdd_times[0] * source.frame_rate;
  if (source.time_step > 0) start = source.time_start / source.time_step;  // Alembic, uniform
  if (source.frame_rate > 0) m.emplace_back("source.frame_rate", Decimal(source.frame_rate));
  if (start != 0) m.emplace_back("source.start_frame", Decimal(start));
  // Alembic: the exact frame times (doubles), which HEAD keeps only as float32.
  if (const std::string times = TimeSamplingText(source); !times.empty())
    m.emplace_back("source.time_sampling", times);
  m.insert(m.end(), options.metadata.begin(), options.metadata.end());
  return m;
}

// A bpvf target out of the sequence's reach, either way: a warning, in the
// options' words, with the rate it was coded at (the fixed bytes included).
void WarnOfAnUnreachedRate(const EncodeOptions& options, const BpvfCalibration& cal,
                           FilePlan* plan) {
  const CodecConfig& cfg = plan->header.config;
  const double vf = double(cfg.vertices) * cfg.frames, fixed = 8.0 * plan->head_bytes.size() / vf;
  char buf[256];
  if (cal.below_reach) {
    std::snprintf(
        buf, sizeof buf,
        "target_value %g is below the lowest rate this sequence reaches (about %.3g bpvf): "
        "coded at that rate",
        options.target_value, cal.lowest_bits_vf + fixed);
    plan->warnings.push_back(buf);
    plan->rate_out_of_reach = true;
  } else if (cal.above_reach) {
    std::snprintf(buf, sizeof buf,
                  "target_value %g is above the highest rate before lossless coding (about %.3g "
                  "bpvf): coded at that rate; target kLossless keeps every bit",
                  options.target_value, cal.highest_bits_vf + fixed);
    plan->warnings.push_back(buf);
    plan->rate_out_of_reach = true;
  }
}

// The checks before anything is read: a mesh, options in range, a backend
// that runs here (plan->kernels), a vertex count the format holds, and
// attributes that fit the mesh.
Status CheckInputAndPickKernels(const FrameReader& input, const EncodeOptions& options,
                                FilePlan* plan) {
  if (!input.has_mesh())
    return InvalidArgumentError(input.path() +
                                ": encoding needs the mesh (OpenOptions::mesh_path)");
  MCW_RETURN_IF_ERROR(ValidateEncodeOptions(options));
  // The Ceres refinement is a module of its own, loaded by the first encode
  // that needs it (a decode never does).
  if (options.refine_clusters) MCW_RETURN_IF_ERROR(LoadRefiner());
  std::string why;
  plan->kernels = kernels::GetKernels(ToKernels(options.backend), &why, options.device);
  if (!plan->kernels) {
    return UnavailableError(std::string("backend ") + BackendName(options.backend) +
                            " is not available: " + why);
  }
  if (input.vertex_count() > kMaxVertices)
    return InvalidArgumentError(input.path() + ": too many vertices for mcw");
  return ValidateAttributes(input.mesh(), input.attributes(), input.path());
}

// The scan of the frames (plan->stats), the topology (plan->topo) and the
// connectivity chunk's payload (returned) need only the input: made at
// once (serial, they delayed the first GOF).
StatusOr<std::vector<uint8_t>> ScanInput(FrameReader& input, FilePlan* plan) {
  Status scanned;
  std::vector<uint8_t> connectivity;
  tbb::parallel_invoke([&] { scanned = ScanSequence(input, &plan->stats); },
                       [&] { plan->topo = BuildTopology(input.mesh()); },
                       [&] { connectivity = EncodeConnectivity(input.mesh()); });
  MCW_RETURN_IF_ERROR(scanned);
  return connectivity;
}

// The file header from the scan and the options, all but the grid
// (MakeHead chooses it).
void FillHeader(const FrameReader& input, const EncodeOptions& options, const SequenceStats& stats,
                FileHeader* header) {
  CodecConfig& cfg = header->config;
  cfg.vertices = stats.vertices;
  cfg.frames = stats.frames;
  cfg.gof_size = options.gof ? options.gof : kDefaultGof;
  cfg.scheme = ToKernels(options.scheme);
  cfg.levels = options.levels;
  cfg.compensation = options.compensation;
  // Affine GOFs need format version 2; every other file stays version 1.
  header->version = options.compensation == Compensation::kAffine || options.format_version == 2
                        ? kMcwFormatVersion
                        : kMcwBaseFormatVersion;
  cfg.format_version = header->version;
  cfg.predictor = options.predictor;
  cfg.rdoq = options.rdoq;
  cfg.target = options.target;
  cfg.target_value = options.target_value;
  header->source = input.info();
  header->faces = input.mesh().face_count();
  header->corners = input.mesh().face_vertices.size();
}

// The grid (2^bpvf_grid_bits steps across the box for a --bpvf target), the
// context coding runs in, and the bytes before the GOFs (HEAD holds the
// grid): made again when a --bpvf target needs a finer grid. Returns the
// per-coordinate RMS the grid was chosen for.
double MakeHead(const FrameReader& input, const EncodeOptions& options,
                const std::vector<uint8_t>& connectivity, int bpvf_grid_bits, FilePlan* plan) {
  CodecConfig& cfg = plan->header.config;
  double rms = 0;
  cfg.grid = ChooseGrid(plan->stats, options.target, options.target_value, &rms, bpvf_grid_bits);
  plan->ctx =
      std::make_unique<CodecContext>(CodecContext{cfg, plan->topo, *plan->kernels, &plan->buffers});
  plan->head_bytes.assign(kMcwSignature, kMcwSignature + 8);
  AppendChunk(&plan->head_bytes, kChunkHeader, SerializeHeader(plan->header));
  plan->header_size = plan->head_bytes.size();
  AppendChunk(&plan->head_bytes, kChunkConnectivity, connectivity);
  plan->connectivity_size = plan->head_bytes.size() - plan->header_size;
  // The metadata chunk counts with the header.
  const size_t before_metadata = plan->head_bytes.size();
  AppendChunk(&plan->head_bytes, kChunkMetadata,
              SerializeMetadata(FileMetadata(options, input.info(), !input.attributes().empty())));
  plan->header_size += plan->head_bytes.size() - before_metadata;
  return rms;
}

// A --bpvf target's rate calibration: the grid made finer where the rate
// needs it (MakeHead again), plan->key_rms the calibrated error level, and
// a warning where the rate is out of reach.
//
// A rate above what the grid reaches (a sequence that travels far compared
// with its detail) takes a finer grid, up to float32's own resolution; one
// out of reach either way is coded at the nearest rate reached, and the
// result says so. The grid: 2^kBpvfGridBits steps across the box, or finer
// where the search's first level is under 32 such steps (a sequence that
// travels far compared with its shape; a high rate). A second search, on the
// finest grid, starts where the first ended.
Status CalibrateRate(FrameReader& input, const EncodeOptions& options,
                     const std::vector<uint8_t>& connectivity, FilePlan* plan) {
  double extent = 0;
  for (int c = 0; c < 3; ++c) extent = std::max(extent, plan->stats.hi[c] - plan->stats.lo[c]);
  if (!(extent > 0)) extent = std::ldexp(plan->header.config.grid.step, kBpvfGridBits);
  const double start_rms = BpvfStartRms(plan->stats, options.target_value);
  const int grid_bits = std::clamp(int(std::ceil(std::log2(32 * extent / start_rms))),
                                   kBpvfGridBits, kFinestGridBits);
  if (grid_bits != kBpvfGridBits) MakeHead(input, options, connectivity, grid_bits, plan);
  MCW_ASSIGN_OR_RETURN(
      BpvfCalibration cal,
      CalibrateBpvf(input, *plan->ctx, options, plan->head_bytes.size(), extent, start_rms));
  if (cal.above_reach && grid_bits < kFinestGridBits) {
    MakeHead(input, options, connectivity, kFinestGridBits, plan);
    MCW_ASSIGN_OR_RETURN(
        cal, CalibrateBpvf(input, *plan->ctx, options, plan->head_bytes.size(), extent, cal.rms));
  }
  plan->key_rms = cal.rms;
  WarnOfAnUnreachedRate(options, cal, plan);
  return Status::Ok();
}

// The figures every GOF's coding reads: the key frames' step, the KG aim and
// a --bpvf target's share for the geometry (the fixed overhead taken off).
void SetGofBudgets(const EncodeOptions& options, FilePlan* plan) {
  const CodecConfig& cfg = plan->header.config;
  plan->key_step = KeyFrameStep(cfg, plan->key_rms / cfg.grid.step);
  // A hair under the target: the per-GOF errors are exact, this covers the
  // order of summation.
  plan->kg_aim = options.target_value * 0.999;
  const uint32_t G = cfg.gof_count();
  // Fixed overhead in bits, for a bpvf target: header, connectivity, index, chunk framing.
  const double overhead_bits = 8.0 * (plan->head_bytes.size() + kFooterSize + kChunkFraming + 4 +
                                      14.0 * G + kChunkFraming * G);
  if (options.target == TargetKind::kBpvf)
    plan->bpvf_geometry_target =
        std::max(0.0, options.target_value - overhead_bits / (double(cfg.vertices) * cfg.frames));
}

// The static attributes come last before the GOFs, outside the --bpvf
// budget (which is per frame; they are coded once whatever the rate).
void AppendAttributes(const FrameReader& input, const EncodeOptions& options, FilePlan* plan) {
  if (input.attributes().empty()) return;
  const size_t before = plan->head_bytes.size();
  AppendChunk(&plan->head_bytes, kChunkAttributes,
              SerializeAttributes(input.mesh(), input.attributes(), options.attributes_bits));
  plan->attributes_size = plan->head_bytes.size() - before;
}

StatusOr<std::unique_ptr<FilePlan>> PlanFile(FrameReader& input, const EncodeOptions& options) {
  auto plan = std::make_unique<FilePlan>();
  plan->t_start = Now();
  MCW_RETURN_IF_ERROR(CheckInputAndPickKernels(input, options, plan.get()));
  MCW_ASSIGN_OR_RETURN(const std::vector<uint8_t> connectivity, ScanInput(input, plan.get()));
  FillHeader(input, options, plan->stats, &plan->header);
  const double rms = MakeHead(input, options, connectivity, kBpvfGridBits, plan.get());
  // Per-coordinate error the key frames are sized for. Max-error: the key
  // frames, like the other frames, are corrected where they exceed the bound,
  // so they aim at the same RMS as the main layer of the frames around them.
  plan->key_rms = rms;
  if (options.target == TargetKind::kMaxError)
    plan->key_rms = kMaxErrorRms[1] * options.target_value;
  if (options.target == TargetKind::kBpvf)
    MCW_RETURN_IF_ERROR(CalibrateRate(input, options, connectivity, plan.get()));
  SetGofBudgets(options, plan.get());
  AppendAttributes(input, options, plan.get());
  return plan;
}

// --max-error E near float32's resolution: the bound's layer can cost more
// than keeping every bit (issue #19 measured 31.0 bpvf against 30.3 for
// --lossless). Where the bound's grid is within kNearLosslessSteps of the
// lossless one, up to four GOFs spread over the sequence are coded both ways
// and the smaller is taken for the whole file: a lossless file meets any
// bound. `options` then becomes the lossless ones (the caller's metadata
// kept) and the result says so.
constexpr double kNearLosslessSteps = 16;

}  // namespace

StatusOr<std::unique_ptr<FilePlan>> PlanFileWithinBound(FrameReader& input,
                                                        EncodeOptions* options) {
  MCW_ASSIGN_OR_RETURN(std::unique_ptr<FilePlan> bound, PlanFile(input, *options));
  if (options->target != TargetKind::kMaxError) return bound;
  double unused = 0;
  const Grid exact_grid = ChooseGrid(bound->stats, TargetKind::kLossless, 0, &unused);
  if (bound->header.config.grid.step > kNearLosslessSteps * exact_grid.step) return bound;
  EncodeOptions exact_options = *options;
  exact_options.target = TargetKind::kLossless;
  exact_options.target_value = 0;
  MCW_ASSIGN_OR_RETURN(std::unique_ptr<FilePlan> exact, PlanFile(input, exact_options));
  MCW_ASSIGN_OR_RETURN(std::vector<SampleGof> sample, ReadSampleGofs(input, bound->header.config));
  uint64_t bound_bytes = 0, exact_bytes = 0;
  for (const SampleGof& s : sample) {
    MCW_ASSIGN_OR_RETURN(GofOutput a, EncodeGofOf(*bound, s.g, s.frames, *options));
    MCW_ASSIGN_OR_RETURN(GofOutput b, EncodeGofOf(*exact, s.g, s.frames, exact_options));
    bound_bytes += a.chunk.size();
    exact_bytes += b.chunk.size();
  }
  if (exact_bytes >= bound_bytes) return bound;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "target_value %g is near float32's resolution: coded lossless (every bit kept), "
                "which is smaller here "
                "(%llu against %llu bytes on sample GOFs)",
                options->target_value, static_cast<unsigned long long>(exact_bytes),
                static_cast<unsigned long long>(bound_bytes));
  exact->warnings.push_back(buf);
  *options = exact_options;
  return exact;
}

}  // namespace mcw
