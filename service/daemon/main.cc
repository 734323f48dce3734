// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcwd: archives the animation caches dropped into watched folders.
//   mcwd watch IN --out OUT [--failed DIR] [--kg P | --bpvf R | --max-error E | --lossless]
//             [--threads N] [--poll] [--delete-source] [--metrics ADDR:PORT] [--log-json]
//   mcwd --config mcwd.toml [--check]
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>

#include <sys/stat.h>
#include <unistd.h>

#include "io/file.h"
#include "pipeline/heap.h"
#include "service/cli/validators.h"
#include "service/daemon/daemon.h"

namespace mcw::daemon {
// From config.cc: the checks the config file and the command line share.
bool ValidListen(const std::string& listen, std::string* why);
std::string FolderKey(const std::string& path);
}  // namespace mcw::daemon

namespace {

const CLI::Validator& kPositiveFinite = mcw::cli::PositiveFinite();

// A folder --check makes sure of: it exists, is a folder, and mcwd may
// create and rename files in it. Returns the exit code (0 when fine).
int CheckFolder(const std::string& what, const std::string& path) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) {
    std::fprintf(stderr, "mcwd: error: %s folder %s: %s\n", what.c_str(), path.c_str(),
                 mcw::ErrnoMessage(errno).c_str());
    return 2;
  }
  if (!S_ISDIR(st.st_mode)) {
    std::fprintf(stderr, "mcwd: error: %s folder %s: not a folder\n", what.c_str(), path.c_str());
    return 2;
  }
  if (::access(path.c_str(), W_OK | X_OK) != 0) {
    std::fprintf(stderr, "mcwd: error: %s folder %s: not writable: %s\n", what.c_str(),
                 path.c_str(), mcw::ErrnoMessage(errno).c_str());
    return 74;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace mcw::daemon;
  mcw::KeepBuffersAllocated();
  CLI::App app{"mcwd: archives the animation caches dropped into watched folders", "mcwd"};
  std::string config_path;
  app.set_version_flag("--version", std::string("mcwd ") + mcw::Version());
  app.add_option("--config", config_path, "mcwd.toml with one [[watch]] section per folder");
  bool check = false;
  app.add_flag("--check", check, "Validate the settings, print them and exit");
  Config cfg;
  WatchConfig w;
  double kg = 0, bpvf = 0, max_error = 0;
  bool lossless = false;
  int threads = 0;
  CLI::App* watch = app.add_subcommand("watch", "Watch one folder");
  watch->fallthrough();  // --metrics and --log-json may come after the subcommand
  watch->add_option("IN", w.in, "Folder to watch")->required();
  watch->add_option("--out", w.out, "Folder for the archives (.mcw + .json)")->required();
  watch->add_option("--failed", w.failed, "Folder for bad inputs (default IN/failed)");
  watch->add_option("--kg", kg, "Target KG error in percent (default 0.5)")->check(kPositiveFinite);
  watch->add_option("--bpvf", bpvf, "Target bits per vertex per frame")->check(kPositiveFinite);
  watch->add_option("--max-error", max_error, "Largest vertex error (input units)")
      ->check(kPositiveFinite);
  watch->add_flag("--lossless", lossless, "Bit-exact archives");
  watch->add_option("--threads", threads, "Encoder threads (default: all cores)")
      ->check(CLI::Range(0, 65536));
  watch->add_flag("--poll", w.poll, "No inotify: scan periodically (network file systems)");
  watch->add_flag("--delete-source", w.delete_source,
                  "Delete inputs once archived and verified (default: IN/done/)");
  watch
      ->add_option("--stable-seconds", w.stable_seconds,
                   "Seconds an input must stay unchanged, 0..86400 (default 1)")
      ->check(CLI::Range(0.0, 86400.0));
  watch
      ->add_option("--rescan-seconds", w.rescan_seconds,
                   "Backstop / polling scan period, up to 86400 (default 30)")
      ->check(kPositiveFinite & CLI::Range(0.0, 86400.0));
  watch->add_flag("--once", cfg.once, "Archive what is there, then exit");
  app.add_option("--metrics", cfg.metrics_listen, "Serve /metrics and /healthz on ADDR:PORT");
  app.add_flag("--log-json", cfg.log_json, "Log one JSON object per line");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  if (!cfg.metrics_listen.empty()) {
    std::string why;
    if (!ValidListen(cfg.metrics_listen, &why)) {
      std::fprintf(stderr, "mcwd: error: --metrics: %s\n", why.c_str());
      return 2;
    }
  }
  if (!config_path.empty()) {
    auto c = LoadConfig(config_path);
    if (!c.ok()) {
      std::fprintf(stderr, "mcwd: error: %s\n", c.status().ToString().c_str());
      return mcw::ExitCodeFor(c.status().code());
    }
    if (!cfg.metrics_listen.empty()) c->metrics_listen = cfg.metrics_listen;
    c->log_json = c->log_json || cfg.log_json;
    cfg = *c;
  } else if (watch->parsed()) {
    const int targets = (kg > 0) + (bpvf > 0) + (max_error > 0) + (lossless ? 1 : 0);
    if (targets > 1) {
      std::fprintf(stderr, "mcwd: error: give one of --kg, --bpvf, --max-error, --lossless\n");
      return 2;
    }
    if (bpvf > 0) {
      w.encode.target = mcw::TargetKind::kBpvf;
      w.encode.target_value = bpvf;
    } else if (max_error > 0) {
      w.encode.target = mcw::TargetKind::kMaxError;
      w.encode.target_value = max_error;
    } else if (lossless) {
      w.encode.target = mcw::TargetKind::kLossless;
    } else {
      w.encode.target_value = kg > 0 ? kg : 0.5;
    }
    w.encode.threads = threads;
    if (FolderKey(w.in) == FolderKey(w.out) ||
        (!w.failed.empty() && FolderKey(w.in) == FolderKey(w.failed))) {
      std::fprintf(stderr, "mcwd: error: %s %s is the watched folder: give another folder\n",
                   FolderKey(w.in) == FolderKey(w.out) ? "--out" : "--failed",
                   FolderKey(w.in) == FolderKey(w.out) ? w.out.c_str() : w.failed.c_str());
      return 2;
    }
    cfg.watches.push_back(w);
  } else {
    std::fprintf(stderr,
                 "mcwd: error: give `watch IN --out OUT` or --config mcwd.toml (see --help)\n");
    return 2;
  }
  if (check) {
    // The folders must be there and writable (mcwd renames files in all of them).
    int code = 0;
    for (const WatchConfig& c : cfg.watches) {
      std::vector<std::pair<std::string, std::string>> folders = {{"in", c.in}, {"out", c.out}};
      // The default IN/failed/ and IN/done/ are made when needed: checked only when there.
      const std::string failed = c.failed.empty() ? mcw::JoinPath(c.in, "failed") : c.failed;
      if (!c.failed.empty() || mcw::PathExists(failed)) folders.push_back({"failed", failed});
      if (mcw::PathExists(mcw::JoinPath(c.in, "done")))
        folders.push_back({"done", mcw::JoinPath(c.in, "done")});
      for (const auto& [what, path] : folders) {
        const int r = CheckFolder(what, path);
        if (r != 0 && code == 0) code = r;
      }
    }
    if (code != 0) return code;
    for (const WatchConfig& c : cfg.watches) {
      std::printf(
          "watch %s -> %s (failed: %s) target %s %g, threads %d, %s, %s, stable %gs, rescan %gs\n",
          c.in.c_str(), c.out.c_str(),
          c.failed.empty() ? (c.in + "/failed").c_str() : c.failed.c_str(),
          mcw::TargetKindName(c.encode.target), c.encode.target_value, c.encode.threads,
          c.poll ? "poll" : "inotify", c.delete_source ? "delete source" : "source to done/",
          c.stable_seconds, c.rescan_seconds);
    }
    if (!cfg.metrics_listen.empty()) std::printf("metrics on %s\n", cfg.metrics_listen.c_str());
    return 0;
  }
  return Run(cfg);
}
