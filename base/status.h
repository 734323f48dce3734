// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Status and StatusOr<T>: how every mcw library reports failure.
//
// No exception crosses a library API. A function that can fail returns a
// [[nodiscard]] Status (or StatusOr<T> carrying a value); the message names the
// file and what is wrong, so a command-line tool can print it as it is.
//
// The codes are a small, stable set. The CLI maps them to the exit codes of the
// design card (see ExitCodeFor): they are part of mcw's contract with scripts.
#pragma once

#include <cassert>
#include <cstdlib>
#include <optional>
#include <string>
#include <utility>

namespace mcw {

enum class StatusCode : int {
  kOk = 0,
  kInvalidArgument = 1,  // the caller asked for something impossible (usage)
  kBadInput = 2,         // input data is invalid: permanent, retrying won't help
  kTruncated = 3,        // input ends early (a special case of bad input)
  kCorrupt = 4,          // checksum or structure mismatch in an mcw file
  kIoError = 5,          // the operating system failed a read/write/rename
  kUnavailable = 6,      // temporary: resource missing now (e.g. no OpenCL)
  kInternal = 7,         // a bug in mcw
};

const char* StatusCodeName(StatusCode code);

class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status Ok() { return Status(); }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }

  // "message" or "code: message" when the message is empty.
  std::string ToString() const;

  // Adds context in front of the message ("reading x.pc2: ..."), keeping the code.
  Status WithContext(const std::string& context) const {
    if (ok()) return *this;
    return Status(code_, context + ": " + message_);
  }

  // Marks an intentionally ignored status.
  void IgnoreError() const {}

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

inline Status InvalidArgumentError(std::string m) {
  return {StatusCode::kInvalidArgument, std::move(m)};
}
inline Status BadInputError(std::string m) { return {StatusCode::kBadInput, std::move(m)}; }
inline Status TruncatedError(std::string m) { return {StatusCode::kTruncated, std::move(m)}; }
inline Status CorruptError(std::string m) { return {StatusCode::kCorrupt, std::move(m)}; }
inline Status IoError(std::string m) { return {StatusCode::kIoError, std::move(m)}; }
inline Status UnavailableError(std::string m) { return {StatusCode::kUnavailable, std::move(m)}; }
inline Status InternalError(std::string m) { return {StatusCode::kInternal, std::move(m)}; }

// Exit codes of the CLI contract: 0 ok, 2 usage, 65 bad input, 74 I/O error,
// 75 temporary failure, 70 internal error.
int ExitCodeFor(StatusCode code);

template <typename T>
class [[nodiscard]] StatusOr {
 public:
  StatusOr(Status status) : status_(std::move(status)) {  // NOLINT: implicit by design
    assert(!status_.ok() && "StatusOr built from an OK status without a value");
    if (status_.ok()) status_ = InternalError("StatusOr constructed from OK status");
  }
  StatusOr(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design

  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }

  T& value() & { return *value_; }
  const T& value() const& { return *value_; }
  T&& value() && { return std::move(*value_); }
  T* operator->() { return &*value_; }
  const T* operator->() const { return &*value_; }
  T& operator*() & { return *value_; }
  const T& operator*() const& { return *value_; }

 private:
  Status status_;
  std::optional<T> value_;
};

}  // namespace mcw

#define MCW_CONCAT_INNER(a, b) a##b
#define MCW_CONCAT(a, b) MCW_CONCAT_INNER(a, b)

// Returns from the enclosing function when `expr` is not OK.
#define MCW_RETURN_IF_ERROR(expr)              \
  do {                                         \
    ::mcw::Status mcw_status_ = (expr);        \
    if (!mcw_status_.ok()) return mcw_status_; \
  } while (0)

// `MCW_ASSIGN_OR_RETURN(auto x, MakeX());` declares x from a StatusOr or returns its error.
#define MCW_ASSIGN_OR_RETURN(lhs, expr) \
  MCW_ASSIGN_OR_RETURN_IMPL(MCW_CONCAT(mcw_statusor_, __LINE__), lhs, expr)
#define MCW_ASSIGN_OR_RETURN_IMPL(tmp, lhs, expr) \
  auto tmp = (expr);                              \
  if (!tmp.ok()) return tmp.status();             \
  lhs = std::move(tmp).value()
