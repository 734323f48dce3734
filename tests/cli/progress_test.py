#!/usr/bin/env python3
# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
"""Progress lines of encode, decode and batch on a terminal (issue #21).

   progress_test.py MCW TESTDATA_DIR

Runs each command with stderr on a pseudo-terminal (stdout on a pipe) and
checks the line it draws: what was done of how much, a rate, and the last
step reaching the total; with -q, or with stderr not a terminal, nothing.
"""
import os
import pty
import re
import shutil
import subprocess
import sys
import tempfile


def run_on_tty(argv):
    """(exit code, stdout, everything written to the terminal)."""
    master, slave = pty.openpty()
    p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=slave, stdin=subprocess.DEVNULL)
    os.close(slave)
    tty = b""
    while True:
        try:
            chunk = os.read(master, 65536)
        except OSError:  # EIO once the child's side is closed
            break
        if not chunk:
            break
        tty += chunk
    out = p.stdout.read()
    p.wait()
    os.close(master)
    return p.returncode, out.decode(), tty.decode(errors="replace")


def expect(cond, what, detail):
    if not cond:
        raise SystemExit(f"FAIL: {what}\n{detail}")
    print(f"ok: {what}")


def main():
    mcw, data = sys.argv[1], sys.argv[2]
    tmp = tempfile.mkdtemp(prefix="mcw-progress-")
    try:
        for n in ("a", "b"):
            shutil.copy(os.path.join(data, "fox.pc2"), os.path.join(tmp, n + ".pc2"))
            shutil.copy(os.path.join(data, "fox.obj"), os.path.join(tmp, n + ".obj"))
        a = os.path.join(tmp, "a")
        code, _, tty = run_on_tty([mcw, "encode", a + ".pc2", "-o", a + ".mcw", "--kg", "1", "--gof", "8",
                                   "--threads", "1"])
        expect(code == 0, "encode runs", tty)
        gofs = re.findall(r"GOF (\d+)/(\d+)  [0-9.]+ M vertex-frames/s", tty)
        expect(gofs and gofs[-1][0] == gofs[-1][1], "encode shows GOFs done up to the total", tty)

        info = subprocess.run([mcw, "info", a + ".mcw", "--json"], capture_output=True, text=True, check=True)
        frames = int(re.search(r'"frames":\s*(\d+)', info.stdout).group(1))
        code, out, tty = run_on_tty([mcw, "decode", a + ".mcw", "-o", os.path.join(tmp, "back.pc2")])
        expect(code == 0, "decode runs", tty)
        steps = re.findall(r"frame (\d+)/(\d+)  [0-9.]+ M vertex-frames/s", tty)
        expect(steps and steps[-1] == (str(frames), str(frames)), f"decode shows frames up to {frames}", tty)
        expect("decoded" in out and "frame " not in out, "the summary goes to stdout, the progress does not", out)

        code, _, tty = run_on_tty([mcw, "decode", a + ".mcw", "-o", os.path.join(tmp, "q.pc2"), "-q"])
        expect(code == 0 and tty == "", "decode -q writes nothing to the terminal", repr(tty))

        piped = subprocess.run([mcw, "decode", a + ".mcw", "-o", os.path.join(tmp, "p.pc2")], capture_output=True,
                               text=True)
        expect(piped.returncode == 0 and "frame " not in piped.stderr, "no progress when stderr is not a terminal",
               piped.stderr)

        out_dir = os.path.join(tmp, "out")
        os.mkdir(out_dir)
        code, out, tty = run_on_tty([mcw, "batch", a + ".pc2", os.path.join(tmp, "b.pc2"), "--out", out_dir,
                                     "--kg", "1", "--threads", "1"])
        expect(code == 0, "batch runs", tty + out)
        expect(re.search(r"file 2/2  [0-9.]+ files/s", tty), "batch shows files done up to 2/2", tty)
        code, out, tty = run_on_tty([mcw, "batch", a + ".pc2", "--out", out_dir, "--kg", "1", "-q"])
        expect(code == 0 and tty == "", "batch -q writes nothing to the terminal", repr(tty))
    finally:
        shutil.rmtree(tmp)


if __name__ == "__main__":
    main()
