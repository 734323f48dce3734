// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The life of one input in mcwd: find, claim, encode, verify, archive (or
// quarantine, or return for a retry), and recovery after a crash.
//
// Links and special files: mcwd never follows a link and never opens what
// is not a regular file. Entries are typed with lstat; a link, FIFO,
// device or socket named like an input part (.pc2 .mdd .obj .glb .gltf .abc
// .done, or the folder of a NAME.done) is moved, as itself, to the failed
// folder with NAME.EXT.reason.json saying what it is; a link or special
// file inside an OBJ frame folder (or named by a .gltf) quarantines that
// input. Claimed parts are checked again in the working folder, so a swap
// after the scan changes nothing. A done/ or failed/ folder that is a link
// is refused: the watch does not start (exit 74, the message names the
// folder), and one that becomes a link later stops inputs from being taken
// (they stay in IN, retried) until it is a real folder again.
//
// Names: an input's archive is OUT/NAME.mcw with OUT/NAME.json, or
// NAME.2.mcw / NAME.2.json, NAME.3..., where an earlier input of that NAME
// (NAME.pc2 beside NAME.glb, the NAME delivered again) has the name; its
// sources go to done/ (done/NAME.k/ for NAME.k). A bad input's parts go to
// failed/ with NAME.reason.json, the k-th of a NAME to failed/NAME.k/ with
// NAME.k.reason.json. No archive, report, source or reason is replaced.
// A .gltf's buffer and image URIs must be plain file names beside it (no
// '/', no '..', once percent-decoded; not a folder, not done/ or failed/,
// not a hidden or temporary file, not a file with an input's extension):
// else the .gltf alone is quarantined, its reason naming the URI. A
// buffer that another .gltf in IN also names is hard-linked (or copied)
// into the claim, not moved: the last of its users takes it.
// A glTF with several clips gives one archive per clip, NAME.CLIP.mcw (the
// clip name made file-safe) with NAME.CLIP.json naming the clip; the
// source moves (or is deleted) only once every clip is archived and
// verified. A name being made is marked OUT/.STEM.reserved (the
// instance's id), so two instances never pick one name.
// The working folder's journal names the archive chosen for what it
// holds: after a crash only that archive is taken as the input's.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "service/daemon/daemon.h"

namespace mcw::daemon {

// An input found in a watched folder: the files (or folder) it is made of.
struct Input {
  enum Kind { kCache, kGltf, kObjFolder, kAlembic } kind = kCache;
  std::string name;                // NAME
  std::vector<std::string> parts;  // names in the folder, primary first
  std::string signature;           // sizes and mtimes of every part
  uint64_t bytes = 0;
  // Not empty: the input is quarantined, unopened, for this reason (a link,
  // a FIFO, a device or socket where a file was expected).
  std::string rejected;
};

// One archive to make of an input: the whole of it, or one clip of a glTF.
struct Target {
  std::string clip;          // animation name, or Alembic mesh path ("" = the first / only / none)
  std::string stem;          // OUT/STEM.mcw, OUT/STEM.json
  bool first_choice = true;  // false: STEM is BASE.k, an earlier input had BASE
};

// Complete-looking inputs of a folder (stability is the caller's business).
std::vector<Input> ScanFolder(const std::string& dir);

class Archiver {
 public:
  Archiver(const WatchConfig& cfg, Log& log, Metrics& metrics, const std::atomic<bool>& stop);
  ~Archiver();

  // Creates the working folder and its lock; recovers orphaned ones.
  Status Start();
  // A new working folder and its lock (work_, lock_path_, lock_fd_).
  Status MakeWorkDir();
  // Anything left in the working folder once an input is done with (a
  // part that could not go back because IN has a new file of its name, a
  // folder that could not be written) must never be taken for the next
  // input's: the folder is left to recovery, its lock released, and a new
  // one is made.
  void LeaveIfNotEmpty();
  // Finishes or returns the inputs of working folders whose owner died.
  void RecoverOrphans();
  // Removes temporaries (ours, from dead processes) from the output folders.
  void RemoveStaleTemporaries();
  // Claims and processes one input; false when another process had it.
  bool Process(const Input& in);

  const WatchConfig& config() const { return cfg_; }
  // Seconds until a failed-transiently input (by its primary part) may be
  // tried again (0 = now).
  double RetryDelay(const std::string& primary) const;

 private:
  enum class Outcome { kArchived, kFailed, kRetry };
  Outcome Handle(const Input& in, const std::string& work);
  Status EncodeAndVerify(const Input& in, const std::string& work, const Target& target,
                         EncodeStats* st, double* verify_s);
  // The first free name of BASE, BASE.2, ... in OUT, marked as ours.
  StatusOr<std::string> Reserve(const std::string& base);
  std::string ReservedBy(const std::string& stem) const;  // the instance id, "" = none
  void ReleaseReservations(const std::string& id);
  // measured: the errors found (lossy targets; 0 for lossless).
  Status Verify(FrameReader& original, const std::string& mcw_path,
                mcw::Metrics* measured = nullptr) const;
  // Moves (or deletes) the sources once every target is archived; keep: to
  // done/ even with --delete-source (clips that could not be archived).
  void Archive(const Input& in, const std::string& work, const std::vector<Target>& targets,
               bool keep);
  void Quarantine(const Input& in, const std::string& work, const Status& why);
  void Return(const Input& in, const std::string& work);
  // The second halves of those, driven by the journal: they move (or
  // delete) whatever is still in `work`, so that recovery can run them
  // again after a kill at any point.
  void FinishArchive(const std::string& work, const std::string& dest, bool del);
  void FinishQuarantine(const std::string& work, const std::string& dest, const std::string& reason,
                        const std::string& text);
  void FinishReturn(const std::string& work);
  StatusOr<std::unique_ptr<FrameReader>> OpenInput(const Input& in, const std::string& dir,
                                                   const std::string& clip = "") const;
  // How OpenInput opens `in` in `dir`: the path and the options.
  std::string InputPath(const Input& in, const std::string& dir) const;
  OpenOptions InputOptions(const Input& in, const std::string& dir, const std::string& clip) const;
  // The metadata an archive of `in` records (source identity, settings), as
  // mcw encode and mcw batch write it; reads every part once.
  StatusOr<std::vector<std::pair<std::string, std::string>>> ArchiveMetadata(
      const Input& in, const std::string& dir, const std::string& clip) const;
  // Ok when the archive at mcw_path records `in`'s bytes and this
  // watch's settings (see MatchesSource); else says what differs.
  Status MadeFromThis(const Input& in, const std::string& dir, const Target& target,
                      const std::string& mcw_path) const;
  Status WriteReport(const Input& in, const Target& target, const EncodeStats& st, double encode_s,
                     double verify_s, bool reused) const;

  WatchConfig cfg_;
  Log& log_;
  Metrics& metrics_;
  const std::atomic<bool>& stop_;
  std::string work_, lock_path_;
  int lock_fd_ = -1;
  struct Backoff {
    int attempts = 0;
    double next = 0;
  };
  std::map<std::string, Backoff> retry_;
};

// Inputs in a working folder, grouped by NAME (for recovery).
std::vector<Input> GroupParts(const std::string& dir);

double MonotonicSeconds();

// `s` with every byte that is not part of valid UTF-8 replaced by U+FFFD:
// JSON logs, reports and reasons stay valid whatever bytes a name has
// (plain-text logs write such bytes as \xNN instead).
std::string ValidUtf8(const std::string& s);

}  // namespace mcw::daemon
