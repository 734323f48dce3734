// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcw codec: encoding, decoding, inspection and evaluation of .mcw files.
//
// This is the one public header of the pipeline library. Encoding streams
// frames from any io FrameReader; a decoded .mcw is itself a FrameReader, so
// it can be written to any format with io's WriteSequence, or compared with
// the original by Evaluate. Nothing here throws; errors are Status.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "io/io.h"

namespace mcw {

// The release of this library, "MAJOR.MINOR.PATCH" (CMake's project(VERSION));
// the programs print it for --version and the encoder records it in every
// file it writes (the metadata chunk's "encoder" entry: "mcw " + Version()).
const char* Version();

// What the encoder aims at.
enum class TargetKind : uint8_t {
  kKg = 0,        // KG error (percent) at or below the value, as close as the allocation allows
  kBpvf = 1,      // total bits per vertex per frame within 5% of the value
  kMaxError = 2,  // every decoded vertex within the value (distance, input units) of its original
  kLossless = 3,  // decoded float32 bit-identical to the input
};
const char* TargetKindName(TargetKind k);

// Geometry compensation (clusters + mean displacements, paper section 2.3).
enum class Compensation : uint8_t {
  kOff = 0,
  kOn = 1,      // every GOF, as in the paper
  kAuto = 2,    // per GOF, when the encoder's estimate says it saves bits
  kAffine = 3,  // every GOF, blended affine motion per cluster (format version 2)
};
const char* CompensationName(Compensation c);

// How quantized coefficients are coded.
enum class Predictor : uint8_t {
  kNone = 0,     // the paper: each coefficient on its own (temporal contexts only)
  kSpatial = 1,  // predicted from already-decoded mesh neighbours, residual context-coded
};
const char* PredictorName(Predictor p);

// The temporal lifting scheme, in the (N, N~) notation of
// Calderbank-Daubechies-Sweldens-Yeo (docs/format.md gives the steps).
enum class Scheme : uint8_t {
  k20 = 0,  // 2-tap prediction, no update
  k22 = 1,  // 2-tap prediction, 2-tap update
  k42 = 2,  // 4-tap prediction, 2-tap update
};
// "2,0", "2,2" or "4,2".
const char* SchemeName(Scheme s);

// Where the codec's kernels run. Every backend gives the same bytes (encode)
// and the same frames (decode); only the speed differs.
enum class Backend : uint8_t {
  kScalar = 0,   // the plain C++ reference
  kHighway = 1,  // SIMD on the host CPU (the default)
  kOpenCL = 2,   // an OpenCL device; may be unavailable (kUnavailable)
};
// "scalar", "highway" or "opencl".
const char* BackendName(Backend b);

struct Progress {
  uint32_t gofs_done = 0, gofs_total = 0;
  uint64_t vertex_frames_done = 0;
  double seconds = 0;
};

struct EncodeOptions {
  TargetKind target = TargetKind::kKg;
  double target_value = 0.5;
  uint32_t gof = 0;  // frames per group of frames, 4..256; 0 = default
  Scheme scheme = Scheme::k42;
  uint32_t levels = 0;  // lifting levels; 0 = as many as the GOF allows
  Compensation compensation = Compensation::kAuto;
  // Format version written: 0 = the lowest the settings need (1; 2 for
  // kAffine). 2 also lets kAuto pick affine GOFs (docs/format.md 5.3): a
  // version-1 reader refuses such files, so it is asked for, not assumed.
  uint16_t format_version = 0;
  Predictor predictor = Predictor::kSpatial;
  double cluster_eps =
      0;  // clustering threshold (eq. 11) in squared grid units; 0 = scaled to the mesh
  bool refine_clusters = true;  // Ceres robust refinement of the cluster motions
  Backend backend = Backend::kHighway;
  int device = -1;  // OpenCL device index (mcw info --backends); -1: MCW_OPENCL_DEVICE, else 0
  int threads = 0;  // 0 = all cores
  uint32_t max_gofs_in_flight = 0;  // GOFs being coded or waiting to be written (the reader holds
                                    // one more, read ahead); 0 = 2 x threads
  std::function<void(const Progress&)> progress;  // called after each GOF (from one thread)
  const std::atomic<bool>* cancel = nullptr;      // set to stop: no further GOF is started
  // The mesh's static attributes (the reader's attributes(), when not
  // empty) are stored once, in an ATTR chunk: every float bit (0), or each
  // table quantized to this many bits per coordinate (1..24) on a uniform
  // grid over its bounding box. They are outside a --bpvf budget.
  uint32_t attributes_bits = 0;
  // Rate-distortion optimised quantization of the wavelet coefficients for
  // error targets (--kg): fewer bits at the same measured error, for more
  // encode time (bench/README.md, "Rate-distortion optimised quantization").
  // Encoder only: the bytes are an ordinary file that every reader decodes.
  // Off by default; on, the settings line of the metadata says rdoq=1.
  bool rdoq = false;
  // Pairs written to the file's metadata chunk after "encoder" (see
  // SourceMetadata: the source's identity and the settings).
  std::vector<std::pair<std::string, std::string>> metadata;
};

// Ok when every field of `options` is in range (the check the Encode* calls
// make first); otherwise kInvalidArgument, the message starting with the
// field's name: "gof must be in 4..256 (or 0: the default)".
Status ValidateEncodeOptions(const EncodeOptions& options);

// The settings that shape a file's bytes, as one canonical line: target,
// GOF, lifting, levels, compensation, predictor, clustering, and how the
// source is opened (fps, weld, clip, and the mesh by its file name: its
// bytes are in the source identity, so the path it was reached by is not). Backend and threads are
// left out: every backend and thread count gives the same bytes.
std::string SettingsText(const EncodeOptions& options, const OpenOptions& open);

// The metadata pairs that tie an archive to its source: created (UTC,
// "YYYY-MM-DDTHH:MM:SSZ"; SOURCE_DATE_EPOCH, where set, gives the time, for
// reproducible files), source.name, source.kind, source.clip (only when
// `clip` is given), source.bytes, source.mtime_ns, source.xxh3_128, settings.
// (The encoder itself writes "encoder" and, where the source gives them,
// source.frame_rate and source.start_frame, the latter when not 0.)
std::vector<std::pair<std::string, std::string>> SourceMetadata(
    const SourceIdentity& source, const std::string& settings,
    const std::string& clip = std::string());

struct GofInfo;

// Bytes per part of a file and the figures derived from them.
struct PartSizes {
  uint64_t header = 0, connectivity = 0, index = 0;
  uint64_t key_frames = 0, labels = 0, displacements = 0, coefficients = 0, corrections = 0;
  uint64_t gof_overhead = 0;  // chunk framing, per-GOF fields
  uint64_t attributes =
      0;  // the ATTR chunk (static UVs, normals, groups), framing included; 0 without one
  uint64_t total = 0;
  uint64_t geometry() const {
    return key_frames + labels + displacements + coefficients + corrections;
  }
  // Counts one GOF chunk of gof.bytes bytes: its parts (key .. corrections)
  // to their sums, the rest of it (framing, per-GOF fields) to gof_overhead.
  // The encoder's figures (EncodeStats) and ReadInfo's (FileInfo) both sum
  // their GOFs so.
  void AddGof(const GofInfo& gof);
};

struct EncodeStats {
  uint32_t vertices = 0, frames = 0, gofs = 0;
  PartSizes sizes;
  double bpvf_total = 0, bpvf_geometry = 0;
  double kg_percent = 0;     // of the decoded result, measured by the encoder
  double max_error = 0;      // largest vertex distance, input units
  double mean_clusters = 0;  // per GOF
  double seconds = 0;
  double refine_seconds = 0;         // summed over GOFs: time spent in the Ceres refinement
  uint32_t peak_gofs_in_flight = 0;  // most GOFs between the limiter and the writer at once
  // What the encode could not do as asked, one line each (e.g. a bpvf
  // target_value out of this sequence's reach, and the rate it was coded
  // at), in EncodeOptions' words ("target_value 8 is ...", "target
  // kLossless ...") as ValidateEncodeOptions' errors are.
  std::vector<std::string> warnings;
};

// How an encode's output file appears at its path: atomically (written
// beside it, then renamed into place) once complete.
struct OutputOptions {
  bool overwrite = false;  // replace an existing file; otherwise its existence is kInvalidArgument
};

// Encodes every frame of `input` into a .mcw at `path`. `input` must have a
// mesh and is read from its first frame to its last (it is not rewound
// after). The bytes depend on `options` and the input only: every backend
// and thread count gives the same file. Errors: kInvalidArgument for
// options out of range (see ValidateEncodeOptions), an input without a
// mesh, or an existing file without output_options.overwrite; kUnavailable when
// options.backend cannot run here or options.cancel was set; the input's
// own errors as they are. On an error nothing appears at `path` (an
// existing file is left as it was).
StatusOr<EncodeStats> EncodeToFile(FrameReader& input, const std::string& path,
                                   const EncodeOptions& options,
                                   const OutputOptions& output_options = {});
// As EncodeToFile, the file's bytes returned; `stats`, when not null, gets
// the figures EncodeToFile returns.
StatusOr<std::vector<uint8_t>> EncodeToMemory(FrameReader& input, const EncodeOptions& options,
                                              EncodeStats* stats = nullptr);
// As EncodeToFile, the file's bytes streamed in order to `write` (e.g. a
// socket or a counter), from one thread at a time. An error `write`
// returns stops the encode and is returned; what was written stays written.
StatusOr<EncodeStats> EncodeToCallback(FrameReader& input, const EncodeOptions& options,
                                       const std::function<Status(const uint8_t*, size_t)>& write);

// Many files in one parallel graph (files and their GOFs overlap). Each item
// is opened when the graph reaches it (open.require_mesh is set) and its
// output appears atomically when complete; `on_done` (called from one thread
// at a time) hears about every item exactly once, in any order, with the
// status EncodeToFile would have returned for it. One item's failure does
// not stop the others; options.cancel stops items not yet started.
struct BatchItem {
  std::string input, output;
  OpenOptions open;
  bool overwrite = false;  // replace an existing output (as output_options.overwrite does for all)
  std::vector<std::pair<std::string, std::string>> metadata;  // added to the options' metadata
  // Called when the item is opened, from the graph: more metadata (e.g. the
  // source's identity, read then rather than before the graph starts).
  std::function<Status(std::vector<std::pair<std::string, std::string>>*)> more_metadata;
};
struct BatchResult {
  Status status;
  EncodeStats stats;
};
void EncodeBatch(const std::vector<BatchItem>& items, const EncodeOptions& options,
                 const OutputOptions& output_options,
                 const std::function<void(size_t, const BatchResult&)>& on_done);

struct DecodeOptions {
  Backend backend = Backend::kHighway;
  int device = -1;  // OpenCL device index (mcw info --backends); -1: MCW_OPENCL_DEVICE, else 0
  int threads = 0;
  // false (default): reads decode whole GOFs and the reader keeps the last
  // ones for the reads that follow (playback, scrubbing within a GOF).
  // true: a read that lies within part of one GOF not held decodes only the
  // coefficients its frames need (the subband prefixes, SamplesNeeded) and
  // keeps nothing: cheaper for frames read once (`mcw decode --frames` of a
  // few frames), dearer for a second read in the same GOF, which decodes
  // again. The frames are the same either way.
  bool partial_reads = false;
};

// An .mcw as a FrameReader: frames are decoded on demand, only the GOFs they
// need (at most two per frame). The reader restores the source's metadata
// (PC2 header, MDD times, OBJ frame names).
StatusOr<std::unique_ptr<FrameReader>> OpenMcw(const std::string& path,
                                               const DecodeOptions& options = {});
StatusOr<std::unique_ptr<FrameReader>> OpenMcwBytes(std::vector<uint8_t> bytes,
                                                    const DecodeOptions& options = {},
                                                    std::string name = "<memory>");
// True when the file starts with the .mcw signature.
bool LooksLikeMcw(const std::string& path);

struct GofInfo {
  uint32_t first_frame = 0, frames = 0, clusters = 0, levels = 0;
  uint64_t offset = 0, bytes = 0;
  uint64_t key = 0, labels = 0, displacements = 0, coefficients = 0, corrections = 0;
};

struct FileInfo {
  uint32_t format_version = 0;  // the major version (HEAD); a reader refuses a newer one
  uint32_t format_minor = 0;  // META "format.minor" (absent: 0); every minor of a major is readable
  uint32_t vertices = 0, frames = 0, faces = 0, gof_size = 0, levels = 0;
  Scheme scheme = Scheme::k42;
  Compensation compensation = Compensation::kAuto;
  Predictor predictor = Predictor::kSpatial;
  TargetKind target = TargetKind::kKg;
  double target_value = 0;
  double grid_step = 0;
  SourceInfo source;
  // The metadata chunk's pairs in file order ("encoder" = "mcw 0.1.0", ...);
  // empty for files written before it existed.
  std::vector<std::pair<std::string, std::string>> metadata;
  std::string encoder;  // the "encoder" entry, or empty
  PartSizes sizes;      // sizes.header includes the metadata chunk
  double bpvf_total = 0, bpvf_geometry = 0;
  std::vector<GofInfo> gofs;
  // The ATTR chunk's content (has_attributes false: none stored).
  struct AttributeTable {
    uint32_t values = 0, corners = 0;  // entries, and corners that use one
    uint32_t bits = 0;                 // 0 lossless (float32 bits); else bits per coordinate
    double step[3] = {0, 0, 0};        // quantized: grid step per coordinate (error <= step / 2)
    // Stored on a grid (values present and bits > 0), and that grid's
    // largest step, the precision it was stored at (unused steps are 0).
    bool quantized() const { return values > 0 && bits > 0; }
    double largest_step() const {
      double s = 0;
      for (double d : step) s = d > s ? d : s;
      return s;
    }
  };
  bool has_attributes = false;
  AttributeTable uvs, normals;  // normals use step[0..2], UVs step[0..1]
  uint32_t statements = 0;      // mtllib / o / g / usemtl / s (glTF: material names)
  uint32_t statement_counts[5] = {0, 0, 0, 0, 0};  // by MeshAttributes::Kind
};
StatusOr<FileInfo> ReadInfo(const std::string& path);
// Ok when `archive`'s metadata says it was made from these bytes
// (source.bytes and source.xxh3_128) with these settings; otherwise an
// error (kCorrupt: other source or settings; kBadInput: nothing recorded)
// saying which differs.
Status MatchesSource(const FileInfo& archive, const SourceIdentity& source,
                     const std::string& settings);
StatusOr<FileInfo> ReadInfoBytes(const std::vector<uint8_t>& bytes,
                                 const std::string& name = "<memory>");

// Distortion of `decoded` against `original` (same vertex and frame counts).
struct Metrics {
  uint32_t vertices = 0, frames = 0;
  double kg_percent = 0;          // Karni-Gotsman: 100 ||A - A'|| / ||A - E(A)||
  double sted_s = 0;              // Vasa-Skala spatial edge-length deviation
  double sted_t = 0;              // and its temporal part
  double max_error = 0;           // largest vertex distance
  double max_error_relative = 0;  // divided by the bounding-box diagonal
  // PSNR under the two definitions in use, both against the bounding-box
  // diagonal of the original: per coordinate (rmse over the 3 V F x, y, z
  // errors) and per vertex (rmse_vertex over the V F vertex distances;
  // sqrt(3) times rmse, so 4.77 dB lower).
  double rmse = 0;            // per coordinate
  double psnr_db = 0;         // 20 log10(diagonal / rmse)
  double rmse_vertex = 0;     // per vertex distance
  double psnr_vertex_db = 0;  // 20 log10(diagonal / rmse_vertex)
  double bbox_diagonal = 0;
};
// `mesh` gives the edges for STED (defaults to the original's mesh).
StatusOr<Metrics> Evaluate(FrameReader& original, FrameReader& decoded, const Mesh* mesh = nullptr);

}  // namespace mcw
