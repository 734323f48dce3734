// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcwd.toml, read with toml++.
//
// Every key is checked: an unknown key (a typo such as `losless`), a value of
// the wrong type or out of range is an error naming the file, the line and
// the key ("mcwd.toml:12: kg: ..."), never a silent default: a mistyped
// target with delete_source = true would otherwise archive lossy and delete
// the originals. The folders of all watches are checked against each other
// too (no folder watched twice, no watch feeding its outputs or failures
// into a watched folder).
#include <toml++/toml.h>

#include <arpa/inet.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "service/daemon/daemon.h"

namespace mcw::daemon {

// Ranges shared with the command line (main.cc); see the declarations there.
constexpr double kMaxSeconds = 86400;
constexpr int64_t kMaxThreads = 65536;

// "ADDR:PORT" with an IPv4 address and a port 0..65535; on failure *why says what is wrong.
bool ValidListen(const std::string& listen, std::string* why) {
  const size_t colon = listen.rfind(':');
  if (colon == std::string::npos) {
    *why = "must be ADDR:PORT (an IPv4 address and a port), got \"" + listen + "\"";
    return false;
  }
  const std::string addr = listen.substr(0, colon), port = listen.substr(colon + 1);
  in_addr a;
  if (inet_pton(AF_INET, addr.c_str(), &a) != 1) {
    *why = "\"" + addr + "\" in \"" + listen + "\" is not an IPv4 address (as 127.0.0.1)";
    return false;
  }
  if (port.empty() || port.size() > 5 ||
      port.find_first_not_of("0123456789") != std::string::npos || std::stoul(port) > 65535) {
    *why = "\"" + port + "\" in \"" + listen + "\" is not a port (0..65535)";
    return false;
  }
  return true;
}

// A folder as compared between watches: absolute, normalized, symlinks resolved where it exists.
std::string FolderKey(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path p = fs::absolute(fs::path(path), ec);
  if (ec) p = fs::path(path);
  fs::path c = fs::weakly_canonical(p, ec);
  std::string s = (ec ? p.lexically_normal() : c.lexically_normal()).string();
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  return s;
}

namespace {

std::string Line(const toml::source_region& r) { return std::to_string(r.begin.line); }

// Collects the first error; every check after it is skipped.
class Checker {
 public:
  explicit Checker(std::string path) : path_(std::move(path)) {}
  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }
  const std::string& path() const { return path_; }

  void Fail(const toml::source_region& at, const std::string& key, const std::string& what) {
    if (ok()) status_ = BadInputError(path_ + ":" + Line(at) + ": " + key + ": " + what);
  }

  // Unknown keys of a table, in file order.
  void OnlyKeys(const toml::table& t, std::initializer_list<const char*> known,
                const std::string& table) {
    for (auto&& [k, v] : t) {
      bool found = false;
      for (const char* name : known) found = found || k.str() == name;
      if (!found) {
        std::string list;
        for (const char* name : known) list += std::string(list.empty() ? "" : ", ") + name;
        Fail(k.source(), std::string(k.str()),
             "unknown key in " + table + " (known: " + list + ")");
      }
    }
  }

  std::optional<bool> Bool(const toml::table& t, const char* key) {
    const toml::node* n = t.get(key);
    if (!n) return std::nullopt;
    if (auto b = n->value_exact<bool>()) return *b;
    Fail(n->source(), key, "must be true or false, got " + Show(*n));
    return std::nullopt;
  }

  std::optional<std::string> String(const toml::table& t, const char* key) {
    const toml::node* n = t.get(key);
    if (!n) return std::nullopt;
    if (auto s = n->value_exact<std::string>()) {
      if (s->empty()) Fail(n->source(), key, "must not be empty");
      return *s;
    }
    Fail(n->source(), key, "must be a string, got " + Show(*n));
    return std::nullopt;
  }

  // A number (integer or float) in (lo, hi] when lo_open, else [lo, hi].
  std::optional<double> Number(const toml::table& t, const char* key, double lo, bool lo_open,
                               double hi, const std::string& range) {
    const toml::node* n = t.get(key);
    if (!n) return std::nullopt;
    if (!n->is_number()) {
      Fail(n->source(), key, "must be " + range + ", got " + Show(*n));
      return std::nullopt;
    }
    const double v =
        n->is_integer() ? double(*n->value_exact<int64_t>()) : *n->value_exact<double>();
    if (!std::isfinite(v) || v < lo || (lo_open && v == lo) || v > hi) {
      Fail(n->source(), key, "must be " + range + ", got " + Show(*n));
      return std::nullopt;
    }
    return v;
  }

  std::optional<int64_t> Integer(const toml::table& t, const char* key, int64_t lo, int64_t hi,
                                 const std::string& range) {
    const toml::node* n = t.get(key);
    if (!n) return std::nullopt;
    auto v = n->value_exact<int64_t>();
    if (!v || *v < lo || *v > hi) {
      Fail(n->source(), key, "must be " + range + ", got " + Show(*n));
      return std::nullopt;
    }
    return *v;
  }

  static std::string Show(const toml::node& n) {
    std::ostringstream s;
    if (n.is_table()) return "a table";
    if (n.is_array()) return "an array";
    if (auto str = n.value_exact<std::string>()) return "\"" + *str + "\"";
    n.visit([&](auto&& x) { s << x; });
    return s.str();
  }

 private:
  std::string path_;
  Status status_;
};

void ReadWatch(Checker& c, const toml::table& t, WatchConfig* w) {
  c.OnlyKeys(t,
             {"in", "out", "failed", "kg", "bpvf", "max_error", "lossless", "threads", "gof",
              "poll", "delete_source", "stable_seconds", "rescan_seconds"},
             "[[watch]]");
  if (!c.ok()) return;
  if (auto v = c.String(t, "in")) w->in = *v;
  if (auto v = c.String(t, "out")) w->out = *v;
  if (auto v = c.String(t, "failed")) w->failed = *v;
  if (!c.ok()) return;
  if (w->in.empty() || w->out.empty()) {
    c.Fail(t.source(), w->in.empty() ? "in" : "out", "missing: every [[watch]] needs in and out");
    return;
  }
  EncodeOptions& o = w->encode;
  o.target = TargetKind::kKg;
  o.target_value = 0.5;
  int targets = 0;
  const char* first_target = nullptr;
  auto target = [&](const char* key, TargetKind kind, std::optional<double> v) {
    if (!v) return;
    if (targets++ > 0) {
      c.Fail(t.get(key)->source(), key,
             std::string("give one target, ") + first_target + " is given too");
      return;
    }
    first_target = key;
    o.target = kind;
    o.target_value = *v;
  };
  const std::string positive = "a positive number";
  target("kg", TargetKind::kKg, c.Number(t, "kg", 0, true, 1e300, positive));
  target("bpvf", TargetKind::kBpvf, c.Number(t, "bpvf", 0, true, 1e300, positive));
  target("max_error", TargetKind::kMaxError, c.Number(t, "max_error", 0, true, 1e300, positive));
  if (auto lossless = c.Bool(t, "lossless"); lossless && *lossless) {
    target("lossless", TargetKind::kLossless, 0.0);
  }
  if (auto v = c.Integer(t, "threads", 0, kMaxThreads,
                         "an integer from 0 (all cores) to " + std::to_string(kMaxThreads)))
    o.threads = int(*v);
  if (auto v = c.Integer(t, "gof", 0, 256, "an integer from 4 to 256, or 0 (the default, 64)")) {
    if (*v != 0 && *v < 4)
      c.Fail(t.get("gof")->source(), "gof",
             "must be an integer from 4 to 256, or 0 (the default, 64), got " + std::to_string(*v));
    o.gof = uint32_t(*v);
  }
  if (auto v = c.Bool(t, "poll")) w->poll = *v;
  if (auto v = c.Bool(t, "delete_source")) w->delete_source = *v;
  const std::string secs = "a number of seconds from 0 to " + std::to_string(int(kMaxSeconds));
  if (auto v = c.Number(t, "stable_seconds", 0, false, kMaxSeconds, secs)) w->stable_seconds = *v;
  if (auto v = c.Number(t, "rescan_seconds", 0, true, kMaxSeconds,
                        "a number of seconds above 0, at most " + std::to_string(int(kMaxSeconds))))
    w->rescan_seconds = *v;
}

// The folders of all watches against each other: a folder is watched once,
// and no watch writes into a watched folder (its out, its failed folder or
// its IN/done/), which would archive its outputs again or pass failures back
// and forth for ever.
void CheckFolders(Checker& c, const std::vector<WatchConfig>& ws,
                  const std::vector<const toml::table*>& tables) {
  std::map<std::string, size_t> ins;
  for (size_t i = 0; i < ws.size() && c.ok(); ++i) {
    const std::string key = FolderKey(ws[i].in);
    auto [it, fresh] = ins.emplace(key, i);
    if (!fresh) {
      c.Fail(tables[i]->get("in")->source(), "in",
             "\"" + ws[i].in + "\" is already watched by the [[watch]] at line " +
                 Line(tables[it->second]->get("in")->source()));
    }
  }
  for (size_t i = 0; i < ws.size() && c.ok(); ++i) {
    const WatchConfig& w = ws[i];
    struct Written {
      const char* key;
      std::string folder;
    };
    std::vector<Written> written = {{"out", w.out}, {"failed", w.failed.empty() ? "" : w.failed}};
    for (const Written& x : written) {
      if (x.folder.empty() || !c.ok()) continue;
      auto it = ins.find(FolderKey(x.folder));
      if (it == ins.end()) continue;
      const toml::source_region& at = tables[i]->get(x.key)->source();
      if (it->second == i) {
        c.Fail(at, x.key,
               "\"" + x.folder + "\" is this watch's in folder too: it must be another folder");
      } else {
        c.Fail(at, x.key,
               "\"" + x.folder + "\" is watched by the [[watch]] at line " +
                   Line(tables[it->second]->get("in")->source()) +
                   ": its files would be taken again");
      }
    }
    // IN/done/ and the default IN/failed/ are where this watch moves its inputs.
    for (const char* sub : {"done", "failed"}) {
      if (!c.ok()) break;
      if (std::string(sub) == "failed" && !w.failed.empty()) continue;
      auto it = ins.find(FolderKey(w.in + "/" + sub));
      if (it != ins.end() && it->second != i) {
        c.Fail(tables[it->second]->get("in")->source(), "in",
               "\"" + ws[it->second].in + "\" is where the [[watch]] at line " +
                   Line(tables[i]->get("in")->source()) + " moves its inputs (" + sub +
                   "/): they would be taken again");
      }
    }
  }
}

}  // namespace

StatusOr<Config> LoadConfig(const std::string& path) {
  // Debian's toml++ reports parse errors as exceptions: they stop here.
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    return BadInputError(path + ":" + std::to_string(e.source().begin.line) + ": " +
                         std::string(e.description()));
  } catch (const std::exception& e) {
    return BadInputError(path + ": " + e.what());
  }
  Checker c(path);
  Config cfg;
  c.OnlyKeys(root, {"metrics", "log", "watch"}, "the top level");
  auto table = [&](const char* key) -> const toml::table* {
    const toml::node* n = root.get(key);
    if (!n) return nullptr;
    if (!n->is_table())
      c.Fail(n->source(), key,
             std::string("must be a table ([") + key + "]), got " + Checker::Show(*n));
    return n->as_table();
  };
  if (const toml::table* m = table("metrics"); m && c.ok()) {
    c.OnlyKeys(*m, {"listen"}, "[metrics]");
    if (auto v = c.String(*m, "listen")) {
      std::string why;
      if (c.ok() && !ValidListen(*v, &why)) c.Fail(m->get("listen")->source(), "listen", why);
      cfg.metrics_listen = *v;
    }
  }
  if (const toml::table* l = table("log"); l && c.ok()) {
    c.OnlyKeys(*l, {"json"}, "[log]");
    if (auto v = c.Bool(*l, "json")) cfg.log_json = *v;
  }
  if (!c.ok()) return c.status();
  const toml::node* wn = root.get("watch");
  if (!wn) return BadInputError(path + ": no [[watch]] section");
  if (!wn->is_array_of_tables()) {
    c.Fail(wn->source(), "watch", "must be [[watch]] tables, got " + Checker::Show(*wn));
    return c.status();
  }
  const toml::array& ws = *wn->as_array();
  if (ws.empty()) return BadInputError(path + ": no [[watch]] section");
  std::vector<const toml::table*> tables;
  for (size_t i = 0; i < ws.size() && c.ok(); ++i) {
    const toml::table* t = ws.get(i)->as_table();
    WatchConfig w;
    ReadWatch(c, *t, &w);
    cfg.watches.push_back(w);
    tables.push_back(t);
  }
  if (c.ok()) CheckFolders(c, cfg.watches, tables);
  if (!c.ok()) return c.status();
  return cfg;
}

}  // namespace mcw::daemon
