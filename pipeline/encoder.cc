// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Whole-sequence encoding: one streaming pass for statistics and the grid,
// then GOF after GOF (each needs its frames plus the next GOF's key frame),
// written as chunks while a GOF's exact reconstruction is settled once the
// next GOF is coded. Memory holds two GOFs, whatever the sequence length.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <optional>
#include <cstdio>
#include <cstdlib>

#include "io/file.h"
#include "pipeline/connectivity.h"
#include "pipeline/container.h"
#include "pipeline/gof.h"
#include "pipeline/encoder.h"
#include "pipeline/kernel_enums.h"

#include <tbb/flow_graph.h>
#include <tbb/parallel_invoke.h>
#include <tbb/task_arena.h>

namespace mcw {
namespace {

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// ||A_g - E(A_g)||^2 over the frames of one GOF.
double KgDenominator(const float* frames, uint32_t n, uint32_t V) {
  double total = 0;
  for (uint32_t f = 0; f < n; ++f) {
    const float* p = frames + size_t(f) * V * 3;
    double sum[3] = {0, 0, 0}, sq = 0;
    for (uint32_t v = 0; v < V; ++v)
      for (int c = 0; c < 3; ++c) {
        sum[c] += p[3 * v + c];
        sq += double(p[3 * v + c]) * p[3 * v + c];
      }
    double csq = 0;
    for (int c = 0; c < 3; ++c) csq += (sum[c] / V) * (sum[c] / V);
    total += std::max(0.0, sq - V * csq);
  }
  return total;
}

}  // namespace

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

namespace {

// Up to four GOFs spread evenly over the file (each the middle of its
// quarter), with the frames each codes: its own and the next GOF's key
// frame, unless it is the last. The trial encodes that choose a plan
// (CalibrateBpvf, PlanFileWithinBound) code these.
struct SampleGof {
  uint32_t g;
  std::vector<float> frames;
};
StatusOr<std::vector<SampleGof>> ReadSampleGofs(FrameReader& input, const CodecConfig& cfg) {
  const uint32_t G = cfg.gof_count(), count = std::min<uint32_t>(G, 4);
  std::vector<SampleGof> out;
  for (uint32_t i = 0; i < count; ++i) {
    const uint32_t g = uint32_t((uint64_t(2 * i + 1) * G) / (2 * count));
    if (!out.empty() && out.back().g == g) continue;
    const uint32_t n = cfg.gof_frames(g) + (g + 1 < G ? 1 : 0);
    SampleGof s{g, std::vector<float>(size_t(n) * cfg.lanes())};
    MCW_RETURN_IF_ERROR(input.ReadFrames(cfg.gof_first(g), n, s.frames.data()));
    out.push_back(std::move(s));
  }
  return out;
}

// bpvf target: the error level whose rate matches. Sample GOFs (a few
// spread over the sequence, at most about a quarter of its frames unless it
// has only one GOF) are coded at trial error levels; the search is a secant
// on the measured log-rate against log-error curve, bracketed once the
// target lies between two levels, and ends when a level lands within
// kCalibrationTolerance of the target or after kCalibrationTrials codings
// (each one costs about a --kg encode of the sample, so their count bounds
// the time a --bpvf encode adds: issue #19 asks for at most twice a --kg
// encode). The key frames get the step of the level found, the details then
// share each GOF's bit budget, which a closed loop on the coded size meets.
// What the calibration found: the error level, and whether the target lies
// outside the rates this grid reaches (bits per vertex-frame of the coded
// GOFs, framing included, at the finest and coarsest levels tried).
struct BpvfCalibration {
  double rms = 0;
  bool above_reach = false, below_reach = false;
  double highest_bits_vf = 0, lowest_bits_vf = 0;
};

constexpr int kCalibrationTrials = 6;
// How far a --bpvf result may land from its target without a warning.
constexpr double kBpvfTolerance = 0.05;
constexpr double kCalibrationTolerance = 0.04;
// d bits / d log(rms) at high rate: 3 coordinates, one bit each per halving.
constexpr double kHighRateBitsPerLog = 3.0 / 0.6931471805599453;

// The sample GOFs a calibration codes: ReadSampleGofs' spread, less one at
// a time (the last, then the first, ...) while they hold more than a
// quarter of the frames; one at least.
std::vector<SampleGof> CalibrationSample(std::vector<SampleGof> all, const CodecConfig& cfg) {
  auto frames_of = [&](const std::vector<SampleGof>& v) {
    uint64_t n = 0;
    for (const SampleGof& s : v) n += cfg.gof_frames(s.g);
    return n;
  };
  while (all.size() > 1 && 4 * frames_of(all) > cfg.frames) {
    // Drop the sample nearest the ends first: the middle ones stay spread.
    all.erase(all.size() % 2 ? all.end() - 1 : all.begin());
  }
  return all;
}

// Where the search starts: the error level a rough model of the dev
// sequences gives for `bpvf` (about 5 bpvf at KG 0.1 %; above that, 3 bits
// more per halving of the error; below it, the rate going with the square
// root of the error), relative to the sequence's spread around each frame's
// centroid, so that a sequence travelling far starts where its shape is.
double BpvfStartRms(const SequenceStats& stats, double bpvf) {
  const double spread =
      std::sqrt(stats.kg_denominator / std::max(1.0, 3.0 * stats.vertices * stats.frames));
  const double at_kg01 = 1e-3 * (spread > 0 ? spread : std::max(1.0, stats.max_abs));
  if (bpvf >= 5) return at_kg01 * std::exp2((5 - bpvf) / 3);
  return at_kg01 * (5 / bpvf) * (5 / bpvf);
}

StatusOr<BpvfCalibration> CalibrateBpvf(FrameReader& input, const CodecContext& ctx,
                                        const EncodeOptions& options, size_t fixed_bytes,
                                        double extent, double start_rms) {
  const CodecConfig& cfg = ctx.config;
  const uint32_t V = cfg.vertices, G = cfg.gof_count();
  const size_t lanes = cfg.lanes();
  const double vf = double(V) * cfg.frames;
  const double target_bits_vf = std::max(1e-3, options.target_value - 8.0 * fixed_bytes / vf);
  MCW_ASSIGN_OR_RETURN(std::vector<SampleGof> read, ReadSampleGofs(input, cfg));
  const std::vector<SampleGof> sample = CalibrationSample(std::move(read), cfg);
  uint64_t sample_vf = 0;
  for (const SampleGof& s : sample) sample_vf += uint64_t(cfg.gof_frames(s.g)) * V;
  auto bits_at = [&](double rms) -> StatusOr<double> {
    const int32_t key_step = KeyFrameStep(cfg, rms / cfg.grid.step);
    double bits = 0;
    for (const SampleGof& s : sample) {
      const uint32_t g = s.g, n = cfg.gof_frames(g);
      const bool has_next = g + 1 < G;
      EncodedKey key = EncodeKeyFrame(ctx, s.frames.data(), key_step);
      EncodedKey next;
      if (has_next) next = EncodeKeyFrame(ctx, &s.frames[size_t(n) * lanes], key_step);
      GofBudget b;
      b.rms_hint = rms;
      b.kind = GofBudget::kDistortion;
      b.value = rms * rms * 3.0 * V * n;
      MCW_ASSIGN_OR_RETURN(EncodedGof e, EncodeGof(ctx, s.frames.data(), n, std::move(key),
                                                   has_next ? &next : nullptr, b, options));
      bits += 8.0 * (e.Serialize().size() + kChunkFraming);
    }
    if (std::getenv("MCW_DEBUG"))
      std::fprintf(stderr, "  calibration rms %.4g: %.4g bits/vf (target %.4g)\n", rms,
                   bits / sample_vf, target_bits_vf);
    return bits / sample_vf;
  };
  // The levels searched: from an eighth of the grid's step (where the key
  // frames' and the details' steps are all 1: nothing finer is coded on
  // this grid) to the whole box (everything zero; `extent`: the box's
  // largest side). Searched in logs: u = log(rms), y = log(bits).
  const double u_min = std::log(cfg.grid.step / 8);
  const double u_max = std::max(u_min, std::log(extent));
  const double y_target = std::log(target_bits_vf);
  BpvfCalibration cal;
  // Points measured; lo: the largest error level over the target, hi: the
  // smallest under it (bits fall as the level rises).
  double u_lo = NAN, y_lo = NAN, u_hi = NAN, y_hi = NAN, u_prev = NAN, y_prev = NAN;
  double u = std::clamp(std::log(start_rms), u_min, u_max);
  for (int trial = 0; trial < kCalibrationTrials; ++trial) {
    MCW_ASSIGN_OR_RETURN(const double b, bits_at(std::exp(u)));
    const double y = std::log(std::max(b, 1e-9));
    if (y > y_target && (std::isnan(u_lo) || u > u_lo)) {
      u_lo = u;
      y_lo = y;
    }
    if (y <= y_target && (std::isnan(u_hi) || u < u_hi)) {
      u_hi = u;
      y_hi = y;
    }
    if (std::abs(y - y_target) < std::log1p(kCalibrationTolerance)) {
      cal.rms = std::exp(u);
      return cal;
    }
    // Out of reach: the finest level is still under the target, or the
    // coarsest still over it.
    if (y < y_target && u <= u_min) {
      cal.above_reach = true;
      cal.highest_bits_vf = b;
      cal.rms = std::exp(u);
      return cal;
    }
    if (y > y_target && u >= u_max) {
      cal.below_reach = true;
      cal.lowest_bits_vf = b;
      cal.rms = std::exp(u);
      return cal;
    }
    // Next level: the secant through the last two points (before there are
    // two, the slope of the high-rate rule, 3 bits per vertex for each
    // halving of the error, at the rate measured, held to 0.15..0.5, the
    // slopes measured on cow over 0.25..28 bpvf; kept between -8 and -0.1
    // after, so a flat stretch of the
    // curve does not throw the level out of range), at most a factor 64
    // away, and inside the bracket once there is one.
    double slope = -std::clamp(kHighRateBitsPerLog / b, 0.15, 0.5);
    if (!std::isnan(u_prev) && u != u_prev)
      slope = std::clamp((y - y_prev) / (u - u_prev), -8.0, -0.1);
    double next = u + std::clamp((y_target - y) / slope, -std::log(64.0), std::log(64.0));
    if (!std::isnan(u_lo) && !std::isnan(u_hi)) {
      // Bracketed: the log-log interpolation between its ends, kept off them.
      const double t = std::clamp((y_lo - y_target) / (y_lo - y_hi), 0.1, 0.9);
      const double inside = u_lo + t * (u_hi - u_lo);
      if (!(next > std::min(u_lo, u_hi) && next < std::max(u_lo, u_hi))) next = inside;
    }
    u_prev = u;
    y_prev = y;
    u = std::clamp(next, u_min, u_max);
  }
  // Out of trials: the level interpolated between the bracket's ends, or the
  // end nearest the target.
  if (!std::isnan(u_lo) && !std::isnan(u_hi)) {
    const double t = std::clamp((y_lo - y_target) / (y_lo - y_hi), 0.0, 1.0);
    cal.rms = std::exp(u_lo + t * (u_hi - u_lo));
  } else {
    cal.rms = std::exp(std::isnan(u_lo) ? u_hi : u_lo);
  }
  return cal;
}

}  // namespace

const char* TargetKindName(TargetKind k) {
  switch (k) {
    case TargetKind::kKg:
      return "kg";
    case TargetKind::kBpvf:
      return "bpvf";
    case TargetKind::kMaxError:
      return "max-error";
    case TargetKind::kLossless:
      return "lossless";
  }
  return "?";
}

const char* CompensationName(Compensation c) {
  switch (c) {
    case Compensation::kOff:
      return "off";
    case Compensation::kOn:
      return "on";
    case Compensation::kAuto:
      return "auto";
    case Compensation::kAffine:
      return "affine";
  }
  return "?";
}

const char* PredictorName(Predictor p) {
  switch (p) {
    case Predictor::kNone:
      return "none";
    case Predictor::kSpatial:
      return "spatial";
  }
  return "?";
}

// Max-error: RMS levels (fractions of the bound) tried for the main layer.
constexpr double kMaxErrorRms[] = {0.25, 0.4, 0.6};

// Default GOF size (frames), chosen by measurement: see bench/README.md.
constexpr uint32_t kDefaultGof = 64;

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
  // Names last, quoted: they may hold spaces.
  // The mesh by its name only: its bytes are in the source identity, and
  // the same mesh reached by another path (./x.obj, /abs/x.obj, a daemon's
  // working folder) is the same setting.
  return std::string(buf) + attributes + " clip=\"" + open.clip + "\" mesh=\"" +
         BaseName(open.mesh_path) + "\"";
}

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

// Everything fixed for a file before its GOFs are coded.
struct FilePlan {
  FileHeader header;
  Topology topo;
  const kernels::Kernels* kernels = nullptr;
  BufferPool buffers;  // the GOF buffers of this file's GOFs, reused from one to the next
  std::unique_ptr<CodecContext> ctx;
  std::vector<uint8_t> head_bytes;  // signature, header chunk, connectivity chunk, metadata, ATTR
  uint64_t header_size = 0, connectivity_size = 0, attributes_size = 0;
  SequenceStats stats;
  std::vector<std::string> warnings;  // for EncodeStats::warnings
  double key_rms = 0, kg_aim = 0, bpvf_geometry_target = 0;
  int32_t key_step = 1;
  double t_start = 0;
};

StatusOr<std::unique_ptr<FilePlan>> PlanFile(FrameReader& input, const EncodeOptions& options) {
  auto plan = std::make_unique<FilePlan>();
  plan->t_start = Now();
  if (!input.has_mesh())
    return InvalidArgumentError(input.path() +
                                ": encoding needs the mesh (OpenOptions::mesh_path)");
  MCW_RETURN_IF_ERROR(ValidateEncodeOptions(options));
  std::string why;
  plan->kernels = kernels::GetKernels(ToKernels(options.backend), &why, options.device);
  if (!plan->kernels) {
    return UnavailableError(std::string("backend ") + BackendName(options.backend) +
                            " is not available: " + why);
  }
  if (input.vertex_count() > kMaxVertices)
    return InvalidArgumentError(input.path() + ": too many vertices for mcw");
  MCW_RETURN_IF_ERROR(ValidateAttributes(input.mesh(), input.attributes(), input.path()));
  // The scan of the frames, the topology and the connectivity bytes need
  // only the input: at once (serial, they delayed the first GOF).
  Status scanned;
  std::vector<uint8_t> connectivity;
  tbb::parallel_invoke([&] { scanned = ScanSequence(input, &plan->stats); },
                       [&] { plan->topo = BuildTopology(input.mesh()); },
                       [&] { connectivity = EncodeConnectivity(input.mesh()); });
  MCW_RETURN_IF_ERROR(scanned);
  const uint32_t V = plan->stats.vertices, F = plan->stats.frames;
  FileHeader& header = plan->header;
  CodecConfig& cfg = header.config;
  cfg.vertices = V;
  cfg.frames = F;
  cfg.gof_size = options.gof ? options.gof : kDefaultGof;
  cfg.scheme = ToKernels(options.scheme);
  cfg.levels = options.levels;
  cfg.compensation = options.compensation;
  // Affine GOFs need format version 2; every other file stays version 1.
  header.version = options.compensation == Compensation::kAffine || options.format_version == 2
                       ? kMcwFormatVersion
                       : kMcwBaseFormatVersion;
  cfg.format_version = header.version;
  cfg.predictor = options.predictor;
  cfg.target = options.target;
  cfg.target_value = options.target_value;
  double rms = 0;
  header.source = input.info();
  header.faces = input.mesh().face_count();
  header.corners = input.mesh().face_vertices.size();
  // The grid, the context coding runs in, and the bytes before the GOFs
  // (HEAD holds the grid): made again when a --bpvf target needs a finer grid.
  auto make_head = [&](int bpvf_grid_bits) {
    cfg.grid = ChooseGrid(plan->stats, options.target, options.target_value, &rms, bpvf_grid_bits);
    plan->ctx = std::make_unique<CodecContext>(
        CodecContext{cfg, plan->topo, *plan->kernels, &plan->buffers});
    plan->head_bytes.assign(kMcwSignature, kMcwSignature + 8);
    AppendChunk(&plan->head_bytes, kChunkHeader, SerializeHeader(header));
    plan->header_size = plan->head_bytes.size();
    AppendChunk(&plan->head_bytes, kChunkConnectivity, connectivity);
    plan->connectivity_size = plan->head_bytes.size() - plan->header_size;
    // The metadata chunk counts with the header.
    const size_t before_metadata = plan->head_bytes.size();
    AppendChunk(
        &plan->head_bytes, kChunkMetadata,
        SerializeMetadata(FileMetadata(options, input.info(), !input.attributes().empty())));
    plan->header_size += plan->head_bytes.size() - before_metadata;
  };
  make_head(kBpvfGridBits);
  // Per-coordinate error the key frames are sized for. Max-error: the key
  // frames, like the other frames, are corrected where they exceed the bound,
  // so they aim at the same RMS as the main layer of the frames around them.
  plan->key_rms = rms;
  if (options.target == TargetKind::kMaxError)
    plan->key_rms = kMaxErrorRms[1] * options.target_value;
  if (options.target == TargetKind::kBpvf) {
    // A rate above what the grid reaches (a sequence that travels far
    // compared with its detail) takes a finer grid, up to float32's own
    // resolution; one out of reach either way is coded at the nearest
    // rate reached, and the result says so.
    // The grid: 2^kBpvfGridBits steps across the box, or finer where the
    // search's first level is under 32 such steps (a sequence that travels
    // far compared with its shape; a high rate). A second search, on the
    // finest grid, starts where the first ended.
    double extent = 0;
    for (int c = 0; c < 3; ++c) extent = std::max(extent, plan->stats.hi[c] - plan->stats.lo[c]);
    if (!(extent > 0)) extent = std::ldexp(cfg.grid.step, kBpvfGridBits);
    const double start_rms = BpvfStartRms(plan->stats, options.target_value);
    const int grid_bits = std::clamp(int(std::ceil(std::log2(32 * extent / start_rms))),
                                     kBpvfGridBits, kFinestGridBits);
    if (grid_bits != kBpvfGridBits) make_head(grid_bits);
    MCW_ASSIGN_OR_RETURN(
        BpvfCalibration cal,
        CalibrateBpvf(input, *plan->ctx, options, plan->head_bytes.size(), extent, start_rms));
    if (cal.above_reach && grid_bits < kFinestGridBits) {
      make_head(kFinestGridBits);
      MCW_ASSIGN_OR_RETURN(
          cal, CalibrateBpvf(input, *plan->ctx, options, plan->head_bytes.size(), extent, cal.rms));
    }
    plan->key_rms = cal.rms;
    const double vf = double(V) * F, fixed = 8.0 * plan->head_bytes.size() / vf;
    char buf[256];
    if (cal.below_reach) {
      std::snprintf(buf, sizeof buf,
                    "--bpvf %g is below the lowest rate this sequence reaches (about %.3g bpvf): "
                    "coded at that rate",
                    options.target_value, cal.lowest_bits_vf + fixed);
      plan->warnings.push_back(buf);
    } else if (cal.above_reach) {
      std::snprintf(buf, sizeof buf,
                    "--bpvf %g is above the highest rate before lossless coding (about %.3g bpvf): "
                    "coded at that rate; "
                    "--lossless keeps every bit",
                    options.target_value, cal.highest_bits_vf + fixed);
      plan->warnings.push_back(buf);
    }
  }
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
        std::max(0.0, options.target_value - overhead_bits / (double(V) * F));
  // The static attributes come last before the GOFs, outside the --bpvf
  // budget (which is per frame; they are coded once whatever the rate).
  if (!input.attributes().empty()) {
    const size_t before = plan->head_bytes.size();
    AppendChunk(&plan->head_bytes, kChunkAttributes,
                SerializeAttributes(input.mesh(), input.attributes(), options.attributes_bits));
    plan->attributes_size = plan->head_bytes.size() - before;
  }
  return plan;
}

// One coded GOF, ready to be written.
struct GofOutput {
  std::vector<uint8_t> chunk;
  uint64_t key = 0, labels = 0, displacements = 0, coefficients = 0, corrections = 0;
  double error = 0, max_error2 = 0, refine_seconds = 0;
  uint32_t clusters = 0;
};

// A key frame at the planned step (KeyFrameStep), or for a --kg target at
// the step described below; n: the frames of the GOF it opens.
//
// For a --kg target: the planned step suits long GOFs, where a key frame's error is a small part of
// the frames it reaches; in a short GOF (a short sequence, a one-frame last GOF, --gof 4) the key
// frame's own error can exceed the GOF's whole budget, which no detail allocation repairs (the
// round-trip fuzzer found a one-frame sequence at KG 1.21 for a target of 0.97). So the step is
// made finer until
//   W(n) * E_key <= kKeyShare * aim^2 * n * den(key)
// with E_key the frame's measured squared error, den(key) its KG denominator
// (so the right side is a share of the budget of n such frames), n the frames
// of the GOF it opens and W(n) its synthesis weight there. A quarter leaves
// room for key errors that add up where they meet (twice their energies at
// worst). Decided from the frame and n alone, so the GOF that ends at this
// key frame codes it the same way.
constexpr double kKeyShare = 0.25;

// A file of one GOF: its key frame opens no other GOF, and no other key
// frame's error meets it, so the step chosen above (for long sequences) is
// only where a search starts: the GOF is coded again with the key frame's
// step made coarser by these factors until the whole GOF no longer meets
// the target, then between the last two, and the smallest result is kept.
// A one-frame file is then its key frame near the target (issue #19: one
// frame of fox asked KG 0.5 got 0.140 at 75.6 bpvf). The search codes the
// GOF up to 13 times, so it runs only for sets of fewer than
// kLoneGofMaxFrames frames (the short inputs of issue #19) of at most
// kLoneGofMaxWork vertex-frames, which bounds the time it adds.
constexpr double kLoneKeyCoarsening[] = {1.5, 2, 3, 4, 6, 8, 12, 16};
constexpr int kLoneKeyBisections = 4;
constexpr uint32_t kLoneGofMaxFrames = 16;
constexpr uint64_t kLoneGofMaxWork = uint64_t(1) << 16;

EncodedKey EncodePlannedKeyFrame(const FilePlan& plan, const EncodeOptions& options,
                                 const float* frame, uint32_t n) {
  const CodecContext& ctx = *plan.ctx;
  const CodecConfig& cfg = ctx.config;
  if (options.target != TargetKind::kKg) return EncodeKeyFrame(ctx, frame, plan.key_step);
  const double aim = plan.kg_aim / 100;
  const double allowed = kKeyShare * aim * aim * n * KgDenominator(frame, 1, cfg.vertices) /
                         KeyFrameWeight(n, cfg.levels, cfg.scheme);
  int32_t step = plan.key_step;
  for (;;) {
    EncodedKey key = EncodeKeyFrame(ctx, frame, step);
    if (step == 1) return key;
    const double e = KeyFrameError(cfg, key, frame);
    if (e <= allowed) return key;
    // The squared error goes with step^2: jump near the step that fits, at
    // least one finer.
    const double fit = std::floor(step * std::sqrt(allowed / e));
    step = std::min<int32_t>(step - 1, static_cast<int32_t>(std::max(1.0, fit)));
  }
}

// Codes GOF g of a planned file from its frames (n, plus the next GOF's key
// frame unless it is the last). A pure function of its inputs: the same bytes
// whatever the thread or the order GOFs run in.
StatusOr<GofOutput> EncodeGofOf(const FilePlan& plan, uint32_t g, const std::vector<float>& frames,
                                const EncodeOptions& options) {
  const CodecContext& ctx = *plan.ctx;
  const CodecConfig& cfg = ctx.config;
  const size_t lanes = cfg.lanes();
  const uint32_t n = cfg.gof_frames(g), V = cfg.vertices;
  const bool has_next = g + 1 < cfg.gof_count();
  // This GOF's key frame and the next one (which that GOF codes too, the
  // same way), at once: a GOF alone at the end of a file keeps two cores busy.
  EncodedKey key, next;
  tbb::parallel_invoke([&] { key = EncodePlannedKeyFrame(plan, options, frames.data(), n); },
                       [&] {
                         if (has_next)
                           next = EncodePlannedKeyFrame(plan, options, &frames[size_t(n) * lanes],
                                                        cfg.gof_frames(g + 1));
                       });
  GofBudget budget;
  budget.rms_hint = plan.key_rms;
  if (options.target == TargetKind::kKg) {
    budget.kind = GofBudget::kDistortion;
    budget.value = (plan.kg_aim / 100) * (plan.kg_aim / 100) * KgDenominator(frames.data(), n, V);
  } else if (options.target == TargetKind::kBpvf) {
    budget.kind = GofBudget::kBits;
    budget.value = plan.bpvf_geometry_target * double(V) * n;
  } else if (options.target == TargetKind::kMaxError) {
    budget.kind = GofBudget::kMaxError;
    budget.value = options.target_value;
  } else {
    budget.kind = GofBudget::kExact;
  }
  EncodedGof enc;
  if (budget.kind == GofBudget::kMaxError) {
    // The smallest total the allocator finds: the main layer at a few RMS
    // levels, the corrections making up the rest.
    size_t best = SIZE_MAX;
    for (double f : kMaxErrorRms) {
      budget.rms_hint = f * options.target_value;
      MCW_ASSIGN_OR_RETURN(
          EncodedGof trial,
          EncodeGof(ctx, frames.data(), n, key, has_next ? &next : nullptr, budget, options));
      const size_t size = trial.Serialize().size();
      if (size < best) {
        best = size;
        enc = std::move(trial);
      }
    }
  } else if (budget.kind == GofBudget::kDistortion && cfg.gof_count() == 1 &&
             n < kLoneGofMaxFrames && uint64_t(n) * V <= kLoneGofMaxWork) {
    const int32_t step = key.step;
    MCW_ASSIGN_OR_RETURN(
        enc, EncodeGof(ctx, frames.data(), n, std::move(key), nullptr, budget, options));
    size_t best = enc.Serialize().size();
    // Codes the GOF with the key frame's step times f; true when it meets
    // the target (and keeps it when it is the smallest so far).
    auto try_factor = [&](double f) -> StatusOr<bool> {
      const int32_t coarser = static_cast<int32_t>(std::min(std::round(step * f), double(1 << 24)));
      EncodedKey wider = EncodeKeyFrame(ctx, frames.data(), coarser);
      MCW_ASSIGN_OR_RETURN(EncodedGof trial, EncodeGof(ctx, frames.data(), n, std::move(wider),
                                                       nullptr, budget, options));
      if (trial.error > budget.value) return false;
      const size_t size = trial.Serialize().size();
      if (size < best) {
        best = size;
        enc = std::move(trial);
      }
      return true;
    };
    // Bracket: the coarsest factor of the ladder that meets the target and
    // the next one, which does not; then halve that bracket (geometrically)
    // kLoneKeyBisections times.
    double good = 1, bad = 0;
    for (double f : kLoneKeyCoarsening) {
      MCW_ASSIGN_OR_RETURN(const bool meets, try_factor(f));
      if (!meets) {
        bad = f;
        break;
      }
      good = f;
    }
    for (int i = 0; bad > 0 && i < kLoneKeyBisections; ++i) {
      const double mid = std::sqrt(good * bad);
      MCW_ASSIGN_OR_RETURN(const bool meets, try_factor(mid));
      (meets ? good : bad) = mid;
    }
  } else {
    MCW_ASSIGN_OR_RETURN(enc, EncodeGof(ctx, frames.data(), n, std::move(key),
                                        has_next ? &next : nullptr, budget, options));
  }
  GofOutput out;
  AppendChunk(&out.chunk, kChunkGof, enc.Serialize());
  out.key = enc.key.size();
  out.labels = enc.labels.size();
  out.displacements = enc.displacements.size();
  out.coefficients = enc.coefficients.size();
  out.corrections = enc.corrections.size();
  out.error = enc.error;
  out.max_error2 = enc.max_error2;
  out.refine_seconds = enc.refine_seconds;
  out.clusters = enc.data.clusters;
  return out;
}

// --max-error E near float32's resolution: the bound's layer can cost more
// than keeping every bit (issue #19 measured 31.0 bpvf against 30.3 for
// --lossless). Where the bound's grid is within kNearLosslessSteps of the
// lossless one, up to four GOFs spread over the sequence are coded both ways
// and the smaller is taken for the whole file: a lossless file meets any
// bound. `options` then becomes the lossless ones (the caller's metadata
// kept) and the result says so.
constexpr double kNearLosslessSteps = 16;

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
                "--max-error %g is near float32's resolution: coded lossless (every bit kept), "
                "which is smaller here "
                "(%llu against %llu bytes on sample GOFs)",
                options->target_value, static_cast<unsigned long long>(exact_bytes),
                static_cast<unsigned long long>(bound_bytes));
  exact->warnings.push_back(buf);
  *options = exact_options;
  return exact;
}

// Writes one file's chunks in order and keeps its figures.
class FileWriter {
 public:
  FileWriter(const FilePlan& plan, EncodeJob& job) : plan_(plan), job_(job) {}

  Status Begin() {
    const CodecConfig& cfg = plan_.header.config;
    st_.vertices = cfg.vertices;
    st_.frames = cfg.frames;
    st_.gofs = cfg.gof_count();
    st_.sizes.header = plan_.header_size;
    st_.sizes.connectivity = plan_.connectivity_size;
    st_.sizes.attributes = plan_.attributes_size;
    st_.warnings = plan_.warnings;
    return job_.sink->Write(plan_.head_bytes.data(), plan_.head_bytes.size());
  }

  Status Add(uint32_t g, const GofOutput& o) {
    const CodecConfig& cfg = plan_.header.config;
    index_.push_back({job_.sink->written(), cfg.gof_first(g), cfg.gof_frames(g)});
    MCW_RETURN_IF_ERROR(job_.sink->Write(o.chunk.data(), o.chunk.size()));
    st_.sizes.key_frames += o.key;
    st_.sizes.labels += o.labels;
    st_.sizes.displacements += o.displacements;
    st_.sizes.coefficients += o.coefficients;
    st_.sizes.corrections += o.corrections;
    st_.sizes.gof_overhead +=
        o.chunk.size() - o.key - o.labels - o.displacements - o.coefficients - o.corrections;
    exact_error_ += o.error;
    max_err2_ = std::max(max_err2_, o.max_error2);
    clusters_ += o.clusters;
    st_.refine_seconds += o.refine_seconds;
    if (job_.options.progress) {
      Progress pr;
      pr.gofs_done = g + 1;
      pr.gofs_total = cfg.gof_count();
      pr.vertex_frames_done = uint64_t(cfg.gof_first(g) + cfg.gof_frames(g)) * cfg.vertices;
      pr.seconds = Now() - plan_.t_start;
      job_.options.progress(pr);
    }
    return Status::Ok();
  }

  Status Finish() {
    std::vector<uint8_t> tail;
    const uint64_t index_at = job_.sink->written();
    AppendChunk(&tail, kChunkIndex, SerializeIndex(index_));
    const std::vector<uint8_t> footer = MakeFooter(index_at);
    tail.insert(tail.end(), footer.begin(), footer.end());
    MCW_RETURN_IF_ERROR(job_.sink->Write(tail.data(), tail.size()));
    st_.sizes.index = tail.size();
    st_.sizes.total = job_.sink->written();
    const double vf = double(st_.vertices) * st_.frames;
    st_.bpvf_total = 8.0 * st_.sizes.total / vf;
    st_.bpvf_geometry = 8.0 * st_.sizes.geometry() / vf;
    WarnOfAMissedRate();
    st_.kg_percent = plan_.stats.kg_denominator > 0
                         ? 100.0 * std::sqrt(exact_error_ / plan_.stats.kg_denominator)
                         : 0;
    st_.max_error = std::sqrt(max_err2_);
    st_.mean_clusters = double(clusters_) / st_.gofs;
    st_.seconds = Now() - plan_.t_start;
    job_.stats = st_;
    return Status::Ok();
  }

 private:
  // A --bpvf file more than kBpvfTolerance off its target says so, with the
  // rate it got, unless the plan has already said the target is out of reach
  // (issue #19: a rate is met or the result says it is not). The calibration
  // samples a few GOFs; another can stop short of its share at the grid's
  // finest steps (a sequence travelling far) or exceed it at its coarsest.
  void WarnOfAMissedRate() {
    const CodecConfig& c = plan_.header.config;
    if (c.target != TargetKind::kBpvf || !(c.target_value > 0)) return;
    for (const std::string& w : st_.warnings)
      if (w.rfind("--bpvf", 0) == 0) return;
    const double off = st_.bpvf_total / c.target_value - 1;
    if (std::abs(off) <= kBpvfTolerance) return;
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  off < 0 ? "--bpvf %g reached %.3g bpvf (%.0f %% under the target)"
                          : "--bpvf %g reached %.3g bpvf (%.0f %% over the target)",
                  c.target_value, st_.bpvf_total, 100 * std::abs(off));
    st_.warnings.push_back(buf);
  }

  const FilePlan& plan_;
  EncodeJob& job_;
  EncodeStats st_;
  std::vector<IndexEntry> index_;
  double exact_error_ = 0, max_err2_ = 0;
  uint64_t clusters_ = 0;
};

// A GOF travelling through the graph.
struct GofItem {
  size_t seq = 0;  // global order: file after file, GOF after GOF
  size_t job = 0;
  uint32_t gof = 0;
  std::shared_ptr<std::vector<float>> frames;
  std::shared_ptr<StatusOr<GofOutput>> result;
};

}  // namespace

void EncodeFiles(std::vector<EncodeJob*>& jobs) {
  if (jobs.empty()) return;
  const EncodeOptions& first = jobs[0]->options;
  const int threads = first.threads > 0 ? first.threads : tbb::this_task_arena::max_concurrency();
  const size_t in_flight =
      first.max_gofs_in_flight ? first.max_gofs_in_flight : size_t(2 * threads);
  std::vector<std::unique_ptr<FilePlan>> plans(jobs.size());
  std::vector<std::unique_ptr<FileWriter>> writers(jobs.size());
  std::atomic<uint32_t> flying{0}, peak_any{0};
  // The frames of GOFs in flight, reused (no zeroing or page faults per GOF).
  Pool<std::vector<float>> frame_buffers;
  size_t cur_job = 0;
  uint32_t cur_gof = 0;
  size_t seq = 0;
  std::mutex settle_mutex;  // the source and the writer may settle jobs at the same time
  auto settle = [&](size_t j) {
    std::lock_guard<std::mutex> lock(settle_mutex);
    if (jobs[j]->settle) jobs[j]->settle(*jobs[j]);
  };
  auto fail = [&](size_t j, const Status& s) {
    bool now = false;
    {
      std::lock_guard<std::mutex> lock(settle_mutex);
      if (!jobs[j]->done) {
        jobs[j]->status = s;
        jobs[j]->done = true;
        now = true;
      }
    }
    if (now) settle(j);
  };
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::flow::graph g;
    // Serial source: plans each file as it reaches it, then reads its GOFs.
    tbb::flow::input_node<GofItem> source(g, [&](tbb::flow_control& fc) -> GofItem {
      while (cur_job < jobs.size()) {
        EncodeJob& job = *jobs[cur_job];
        const bool cancelled = job.options.cancel && job.options.cancel->load();
        if (cancelled) {
          for (size_t j = cur_job; j < jobs.size(); ++j) fail(j, UnavailableError("cancelled"));
          break;
        }
        if (!plans[cur_job] && !job.done && job.open) {
          Status os = job.open(job);
          if (!os.ok()) fail(cur_job, os);
        }
        if (!plans[cur_job] && !job.done) {
          auto plan = PlanFileWithinBound(*job.input, &job.options);
          if (!plan.ok()) {
            fail(cur_job, plan.status());
          } else {
            plans[cur_job] = std::move(*plan);
            writers[cur_job] = std::make_unique<FileWriter>(*plans[cur_job], job);
          }
        }
        if (job.done || cur_gof >= plans[cur_job]->header.config.gof_count()) {
          ++cur_job;
          cur_gof = 0;
          continue;
        }
        const CodecConfig& cfg = plans[cur_job]->header.config;
        GofItem item;
        item.seq = seq++;
        item.job = cur_job;
        item.gof = cur_gof;
        const uint32_t n = cfg.gof_frames(cur_gof) + (cur_gof + 1 < cfg.gof_count() ? 1 : 0);
        item.frames = std::make_shared<std::vector<float>>(frame_buffers.Get());
        item.frames->resize(size_t(n) * cfg.lanes());
        Status rs = job.input->ReadFrames(cfg.gof_first(cur_gof), n, item.frames->data());
        if (!rs.ok()) item.result = std::make_shared<StatusOr<GofOutput>>(rs);
        ++cur_gof;
        return item;
      }
      fc.stop();
      return {};
    });
    tbb::flow::limiter_node<GofItem> limiter(g, in_flight);
    // Parallel: the GOFs themselves.
    tbb::flow::function_node<GofItem, GofItem> work(g, tbb::flow::unlimited, [&](GofItem item) {
      // Past the limiter: counted until the writer is done with it.
      const uint32_t now = ++flying;
      uint32_t prev = peak_any.load();
      while (now > prev && !peak_any.compare_exchange_weak(prev, now)) {
      }
      if (!item.result) {
        if (jobs[item.job]->done) {
          item.result = std::make_shared<StatusOr<GofOutput>>(
              UnavailableError("skipped after an earlier error"));
        } else {
          item.result = std::make_shared<StatusOr<GofOutput>>(
              EncodeGofOf(*plans[item.job], item.gof, *item.frames, jobs[item.job]->options));
        }
      }
      if (item.frames) frame_buffers.Put(std::move(*item.frames));
      item.frames.reset();
      return item;
    });
    tbb::flow::sequencer_node<GofItem> order(g, [](const GofItem& item) { return item.seq; });
    // Serial: write each file's chunks in order.
    tbb::flow::function_node<GofItem, tbb::flow::continue_msg> write(
        g, tbb::flow::serial, [&](const GofItem& item) {
          EncodeJob& job = *jobs[item.job];
          if (!job.done) {
            Status s = item.result->status();
            if (s.ok() && item.gof == 0) s = writers[item.job]->Begin();
            if (s.ok()) s = writers[item.job]->Add(item.gof, item.result->value());
            if (s.ok() && item.gof + 1 == plans[item.job]->header.config.gof_count()) {
              s = writers[item.job]->Finish();
              if (s.ok() && job.commit) s = job.commit(job);
              if (s.ok()) {
                job.stats.peak_gofs_in_flight = peak_any.load();
                {
                  std::lock_guard<std::mutex> lock(settle_mutex);
                  job.done = true;
                }
                settle(item.job);
                plans[item.job].reset();  // the plan holds the topology: free it now
              }
            }
            if (!s.ok()) fail(item.job, s);
          }
          --flying;
          return tbb::flow::continue_msg();
        });
    tbb::flow::make_edge(source, limiter);
    tbb::flow::make_edge(limiter, work);
    tbb::flow::make_edge(work, order);
    tbb::flow::make_edge(order, write);
    tbb::flow::make_edge(write, limiter.decrementer());
    source.activate();
    g.wait_for_all();
  });
  for (size_t j = 0; j < jobs.size(); ++j)
    if (!jobs[j]->done) fail(j, UnavailableError("cancelled"));
}

StatusOr<EncodeStats> Encode(FrameReader& input, OutputSink& sink, const EncodeOptions& options) {
  EncodeJob job;
  job.input = &input;
  job.options = options;
  job.sink = &sink;
  std::vector<EncodeJob*> jobs{&job};
  EncodeFiles(jobs);
  if (!job.status.ok()) return job.status;
  return job.stats;
}

namespace {

class VectorSink final : public OutputSink {
 public:
  Status Write(const uint8_t* p, size_t n) override {
    bytes.insert(bytes.end(), p, p + n);
    written_ += n;
    return Status::Ok();
  }
  std::vector<uint8_t> bytes;
};

class FileSink final : public OutputSink {
 public:
  explicit FileSink(AtomicFile f) : file(std::move(f)) {}
  Status Write(const uint8_t* p, size_t n) override {
    written_ += n;
    return file.Write(p, n);
  }
  AtomicFile file;
};

}  // namespace

StatusOr<EncodeStats> EncodeToFile(FrameReader& input, const std::string& path,
                                   const EncodeOptions& options,
                                   const OutputOptions& output_options) {
  MCW_ASSIGN_OR_RETURN(AtomicFile f, AtomicFile::Create(path, output_options.overwrite));
  FileSink sink(std::move(f));
  MCW_ASSIGN_OR_RETURN(EncodeStats st, Encode(input, sink, options));
  MCW_RETURN_IF_ERROR(sink.file.Commit());
  return st;
}

void EncodeBatch(const std::vector<BatchItem>& items, const EncodeOptions& options,
                 const OutputOptions& output_options,
                 const std::function<void(size_t, const BatchResult&)>& on_done) {
  struct Item {
    EncodeJob job;
    std::unique_ptr<FrameReader> reader;
    std::unique_ptr<FileSink> sink;
  };
  std::vector<std::unique_ptr<Item>> all(items.size());
  std::vector<EncodeJob*> jobs;
  for (size_t i = 0; i < items.size(); ++i) {
    all[i] = std::make_unique<Item>();
    Item& it = *all[i];
    it.job.options = options;
    it.job.open = [&, i](EncodeJob& job) -> Status {
      Item& me = *all[i];
      OpenOptions oo = items[i].open;
      oo.require_mesh = true;
      MCW_ASSIGN_OR_RETURN(me.reader, OpenSequence(items[i].input, oo));
      job.options.metadata.insert(job.options.metadata.end(), items[i].metadata.begin(),
                                  items[i].metadata.end());
      if (items[i].more_metadata)
        MCW_RETURN_IF_ERROR(items[i].more_metadata(&job.options.metadata));
      MCW_ASSIGN_OR_RETURN(
          AtomicFile f,
          AtomicFile::Create(items[i].output, output_options.overwrite || items[i].overwrite));
      me.sink = std::make_unique<FileSink>(std::move(f));
      job.input = me.reader.get();
      job.sink = me.sink.get();
      return Status::Ok();
    };
    it.job.commit = [&, i](EncodeJob&) { return all[i]->sink->file.Commit(); };
    it.job.settle = [&, i](EncodeJob& job) {
      Item& me = *all[i];
      me.sink.reset();  // an uncommitted temporary is removed here
      me.reader.reset();
      on_done(i, BatchResult{job.status, job.stats});
    };
    jobs.push_back(&it.job);
  }
  EncodeFiles(jobs);
}

StatusOr<EncodeStats> EncodeToCallback(FrameReader& input, const EncodeOptions& options,
                                       const std::function<Status(const uint8_t*, size_t)>& write) {
  class CallbackSink final : public OutputSink {
   public:
    explicit CallbackSink(const std::function<Status(const uint8_t*, size_t)>& w) : w_(w) {}
    Status Write(const uint8_t* p, size_t n) override {
      written_ += n;
      return w_(p, n);
    }

   private:
    const std::function<Status(const uint8_t*, size_t)>& w_;
  };
  CallbackSink sink(write);
  return Encode(input, sink, options);
}

StatusOr<std::vector<uint8_t>> EncodeToMemory(FrameReader& input, const EncodeOptions& options,
                                              EncodeStats* stats) {
  VectorSink sink;
  MCW_ASSIGN_OR_RETURN(EncodeStats st, Encode(input, sink, options));
  if (stats) *stats = st;
  return std::move(sink.bytes);
}

}  // namespace mcw
