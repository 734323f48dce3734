#!/usr/bin/env bash
# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# Checks what an install tree gives systemd and man:
#   systemd_check.sh PREFIX        (PREFIX from cmake --install build --prefix PREFIX,
#                                   or /usr for the installed .deb)
# - lib/systemd/system/mcwd.service: every placeholder filled in, ExecStart=
#   naming PREFIX/bin/mcwd, no error or warning from systemd-analyze verify,
#   and an exposure of 2.5 or less from systemd-analyze security --offline;
# - etc/mcwd/mcwd.toml passes the unit's own ExecStartPre (mcwd --check);
# - lib/sysusers.d/mcwd.conf makes the mcwd user and group (a dry run of
#   systemd-sysusers on an empty root), and lib/tmpfiles.d/mcwd.conf, where
#   installed, makes its folders owned by them (in a scratch root);
# - share/man/man1/mcw.1 and share/man/man8/mcwd.8 render without a warning.
# Works without systemd running (a container, a chroot). Needs Debian's
# systemd (systemd-analyze, systemd-sysusers, systemd-tmpfiles) and groff-base;
# man-db, where installed, lets verify check the unit's Documentation= too.
# Exit status: 0 all good, 1 a check failed, 2 usage, 77 (skip) when
# systemd-analyze is not installed.
set -uo pipefail

[ $# -eq 1 ] || { echo "usage: systemd_check.sh PREFIX" >&2; exit 2; }
prefix=$1
prefix=$(cd "$prefix" 2>/dev/null && pwd) || { echo "systemd_check: $1: no such folder" >&2; exit 2; }
max_exposure=2.5

if ! command -v systemd-analyze >/dev/null; then
  echo "systemd_check: SKIP: systemd-analyze is not installed (Debian package systemd)" >&2
  exit 77
fi

failures=0
fail() { echo "systemd_check: FAIL: $*" >&2; failures=$((failures + 1)); }
pass() { echo "systemd_check: ok: $*"; }
need() { command -v "$1" >/dev/null || { fail "$1 is not installed (Debian package $2)"; return 1; }; }

scratch=$(mktemp -d "${TMPDIR:-/tmp}/systemd_check.XXXXXX")
trap 'rm -rf "$scratch"' EXIT

unit=$prefix/lib/systemd/system/mcwd.service
sysusers=$prefix/lib/sysusers.d/mcwd.conf
tmpfiles=$prefix/lib/tmpfiles.d/mcwd.conf
# As the install rules do: the /usr prefix (the .deb) keeps its settings in /etc.
etc=$prefix/etc
[ "$prefix" = /usr ] && etc=/etc
config=$etc/mcwd/mcwd.toml
for f in "$unit" "$sysusers" "$config" "$prefix/bin/mcwd" \
         "$prefix/share/man/man1/mcw.1" "$prefix/share/man/man8/mcwd.8"; do
  [ -e "$f" ] || fail "$f is missing"
done

# --- the unit -------------------------------------------------------------
if [ -f "$unit" ]; then
  if grep -n '@[A-Z_]*@' "$unit" >&2; then
    fail "$unit: placeholders left unfilled (above)"
  fi
  grep -q "^ExecStart=$prefix/bin/mcwd " "$unit" || fail "$unit: ExecStart= does not run $prefix/bin/mcwd"

  # verify reports problems of the unit as lines naming it ("FILE:LINE: ...",
  # "mcwd.service: ..."), some only as warnings with exit status 0; lines about
  # the environment (no systemd as PID 1, no bus) name no unit and are shown
  # but not counted. Documentation=man:mcwd(8) is checked by running man on
  # the installed page, which needs man-db.
  man_opt=--man=no
  if command -v man >/dev/null; then man_opt=--man=yes; fi
  out=$(MANPATH=$prefix/share/man: SYSTEMD_LOG_COLOR=0 systemd-analyze verify "$man_opt" "$unit" 2>&1)
  rc=$?
  [ -n "$out" ] && printf '%s\n' "$out" | sed 's/^/  verify: /' >&2
  if [ $rc -ne 0 ] || grep -q 'mcwd\.service' <<<"$out"; then
    fail "systemd-analyze verify $unit (exit $rc, messages above)"
  else
    pass "systemd-analyze verify $man_opt: no error, no warning"
  fi
  [ "$man_opt" = --man=no ] && echo "systemd_check: note: man-db is not installed: Documentation= not checked"

  # The overall figure: "→ Overall exposure level for mcwd.service: 0.9 SAFE".
  out=$(SYSTEMD_LOG_COLOR=0 systemd-analyze security --offline=yes --no-pager "$unit" 2>&1)
  rc=$?
  exposure=$(printf '%s\n' "$out" | sed -n 's/.*Overall exposure level for [^:]*: *\([0-9][0-9.]*\).*/\1/p' | tail -1)
  if [ -z "$exposure" ]; then
    printf '%s\n' "$out" | sed 's/^/  security: /' >&2
    fail "systemd-analyze security --offline=yes printed no overall exposure (exit $rc)"
  else
    echo "systemd_check: exposure of mcwd.service: $exposure (at most $max_exposure)"
    if awk -v e="$exposure" -v m="$max_exposure" 'BEGIN { exit !(e > m) }'; then
      # The settings that cost: the lines ending in their share of exposure.
      printf '%s\n' "$out" | awk '$NF ~ /^[0-9]+\.[0-9]+$/' | sed 's/^/  security: /' >&2
      fail "exposure $exposure is above $max_exposure (the settings that cost are listed above)"
    else
      pass "systemd-analyze security: $(printf '%s\n' "$out" | grep 'Overall exposure' | sed 's/^[^O]*//')"
    fi
  fi
fi

# --- the settings, as the unit's ExecStartPre checks them ---------------------
# --check also wants the folders to exist and be writable: the example's
# folders are made under a scratch root and the settings pointed there.
if [ -x "$prefix/bin/mcwd" ] && [ -f "$config" ]; then
  mkdir -p "$scratch/settings"
  while IFS= read -r dir; do mkdir -p "$scratch/settings$dir"; done < <(
    sed -nE 's/^[[:space:]]*(in|out|failed)[[:space:]]*=[[:space:]]*"([^"]+)".*/\2/p' "$config")
  sed -E "s|^([[:space:]]*(in\|out\|failed)[[:space:]]*=[[:space:]]*\")/|\1$scratch/settings/|" "$config" \
    >"$scratch/settings/mcwd.toml"
  if out=$("$prefix/bin/mcwd" --config "$scratch/settings/mcwd.toml" --check 2>&1); then
    pass "mcwd --config $config --check (its folders made under a scratch root)"
  else
    printf '%s\n' "$out" | sed 's/^/  mcwd: /' >&2
    fail "mcwd --config $config --check"
  fi
fi

# --- the account ----------------------------------------------------------
if [ -f "$sysusers" ] && need systemd-sysusers systemd; then
  # An empty root: the entry must create both, whatever this machine has.
  out=$(systemd-sysusers --dry-run --root="$scratch/dry" "$sysusers" 2>&1)
  rc=$?
  if [ $rc -ne 0 ] || grep -q "^$sysusers:" <<<"$out" ||
     ! grep -q "Creating group 'mcwd'" <<<"$out" ||
     ! grep -q "Creating user 'mcwd'" <<<"$out"; then
    printf '%s\n' "$out" | sed 's/^/  sysusers: /' >&2
    fail "systemd-sysusers --dry-run $sysusers (exit $rc)"
  else
    pass "sysusers.d entry: $(printf '%s\n' "$out" | grep "Creating user 'mcwd'")"
  fi
fi

# --- the folders, where a tmpfiles.d entry is installed ---------------------
# systemd-tmpfiles refuses to run without /proc, even with --root=.
if [ -f "$tmpfiles" ] && [ ! -r /proc/self/stat ]; then
  echo "systemd_check: note: /proc is not mounted: $tmpfiles not tried"
elif [ -f "$tmpfiles" ] && [ -f "$sysusers" ] && need systemd-tmpfiles systemd; then
  root=$scratch/root
  mkdir -p "$root/etc"
  out=$( { systemd-sysusers --root="$root" "$sysusers" &&
           systemd-tmpfiles --root="$root" --create "$tmpfiles"; } 2>&1)
  rc=$?
  uid=$(awk -F: '$1 == "mcwd" { print $3 }' "$root/etc/passwd" 2>/dev/null)
  bad=""
  while read -r type path _ user _; do
    case "$type" in d|D) ;; *) continue ;; esac
    [ -d "$root$path" ] || { bad="$bad $path(missing)"; continue; }
    if [ "$user" = mcwd ] && [ "$(stat -c %u "$root$path")" != "$uid" ]; then bad="$bad $path(owner)"; fi
  done < "$tmpfiles"
  if [ $rc -ne 0 ] || [ -z "$uid" ] || [ -n "$bad" ] || grep -q "^$tmpfiles:" <<<"$out"; then
    printf '%s\n' "$out" | sed 's/^/  tmpfiles: /' >&2
    fail "systemd-tmpfiles --create $tmpfiles (exit $rc)${bad:+, wrong:$bad}"
  else
    pass "tmpfiles.d entry makes its folders owned by mcwd"
  fi
fi

# --- the man pages ----------------------------------------------------------
for page in "$prefix/share/man/man1/mcw.1" "$prefix/share/man/man8/mcwd.8"; do
  [ -f "$page" ] || continue
  need groff groff-base || break
  # -ww: every warning; -z: format, print nothing. Any message is a failure.
  out=$(groff -man -Tutf8 -ww -z "$page" 2>&1)
  rc=$?
  name=${page##*/}
  if [ $rc -ne 0 ] || [ -n "$out" ]; then
    printf '%s\n' "$out" | sed 's/^/  groff: /' >&2
    fail "$page does not render cleanly (exit $rc)"
  elif ! grep -q "^\.TH $(echo "${name%.*}" | tr "[:lower:]" "[:upper:]") ${name##*.} " < <(head -n 20 "$page"); then
    fail "$page: no .TH line naming ${name%.*}(${name##*.})"
  else
    lines=$(groff -man -Tutf8 "$page" 2>/dev/null | wc -l)
    pass "$name renders without warnings ($lines lines)"
  fi
  if command -v mandoc >/dev/null; then
    if out=$(mandoc -Tlint "$page" 2>&1) && [ -z "$out" ]; then
      pass "mandoc -Tlint $name"
    else
      printf '%s\n' "$out" | sed 's/^/  mandoc: /' >&2
      fail "mandoc -Tlint $page"
    fi
  fi
done

if [ $failures -ne 0 ]; then
  echo "systemd_check: $failures check(s) failed" >&2
  exit 1
fi
echo "systemd_check: all checks passed"
