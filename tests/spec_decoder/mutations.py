#!/usr/bin/env python3
# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
"""Deterministic mutations of the golden .mcw files, decoded by `mcw decode`
and by the spec decoder: both must accept or both refuse every mutation, and
when both accept they must give the same float32 frames.

The mutations follow docs/format.md: flipped bytes with the chunk's CRC-32C
made right again (2.2), bytes and chunks inserted or removed between chunks
with the index and footer rewritten (12), retyped and duplicated chunks
(5.1, 15 item 2), GOFs that do not tile the file (15 item 4), HEAD, GOF,
INDX and META fields set at and beyond their limits (3, 6.1, 12.1, 13), and
over-long and non-minimal varints (1.1).

Usage: mutations.py MCW SPEC_DECODER GOLDEN_DIR [--keep DIR] [--all] [-v]
(--all: every mutation generated, not the sample of 420 that ctest runs)
Exit 0 when there is no disagreement (and no crash or timeout), 1 otherwise.
"""

import concurrent.futures
import os
import random
import re
import shutil
import struct
import subprocess
import sys
import tempfile

SIG = b"\x89MCW\r\n\x1a\n"
TIMEOUT_S = 60

# --- 2.2: CRC-32C --------------------------------------------------------

_CRC_TABLE = []
for _i in range(256):
    _c = _i
    for _ in range(8):
        _c = (_c >> 1) ^ (0x82F63B78 if _c & 1 else 0)
    _CRC_TABLE.append(_c)
assert len(_CRC_TABLE) == 256


def crc32c(data):
    crc = 0xFFFFFFFF
    for b in data:
        crc = (crc >> 8) ^ _CRC_TABLE[(crc ^ b) & 0xFF]
    return crc ^ 0xFFFFFFFF


assert crc32c(b"123456789") == 0xE3069283

# --- 1.1: varints ---------------------------------------------------------


def var(v, width=None, last=None):
    """LEB128 of v; width pads it to that many bytes (non-minimal); last, when
    given, replaces the final byte's 7 value bits (for 10-byte encodings)."""
    out = []
    while True:
        b = v & 0x7F
        v >>= 7
        if v == 0 and (width is None or len(out) + 1 >= width):
            out.append(b)
            break
        out.append(b | 0x80)
    if last is not None:
        out[-1] = last
    return bytes(out)


def read_var(data, pos):
    v = 0
    shift = 0
    while True:
        b = data[pos]
        pos += 1
        v |= (b & 0x7F) << shift
        shift += 7
        if not b & 0x80:
            return v, pos


def u8(v):
    return struct.pack("<B", v)


def u16(v):
    return struct.pack("<H", v)


def u32(v):
    return struct.pack("<I", v)


def u64(v):
    return struct.pack("<Q", v)


def f64bits(x):
    return struct.unpack("<Q", struct.pack("<d", x))[0]


def f32bits(x):
    return struct.unpack("<I", struct.pack("<f", x))[0]


F64_NAN = 0x7FF8000000000000
F64_INF = 0x7FF0000000000000
F64_NEG_INF = 0xFFF0000000000000
F64_NEG_ZERO = 0x8000000000000000
F64_MIN_SUB = 0x0000000000000001
F32_NAN = 0x7FC00000
F32_INF = 0x7F800000
F32_NEG_INF = 0xFF800000

# --- 3: HEAD payload ------------------------------------------------------

HEAD_FIELDS = [
    ("version", "u16"), ("V", "var"), ("F", "var"), ("T", "var"), ("scheme", "u8"),
    ("levels", "var"), ("compensation", "u8"), ("predictor", "u8"), ("target", "u8"),
    ("target_value", "f64"), ("step", "f64"), ("origin0", "f64"), ("origin1", "f64"),
    ("origin2", "f64"), ("faces", "var"), ("corners", "var"), ("format", "u8"),
    ("frame_rate", "f64"), ("pc2_start", "f32"), ("pc2_rate", "f32"), ("time_count", "var"),
]
FIXED = {"u8": 1, "u16": 2, "f32": 4, "f64": 8}


def enc_field(kind, v):
    if kind == "var":
        return var(v)
    return v.to_bytes(FIXED[kind], "little")


class Head:
    def __init__(self, payload):
        self.v = {}
        pos = 0
        for name, kind in HEAD_FIELDS:
            if kind == "var":
                self.v[name], pos = read_var(payload, pos)
            else:
                n = FIXED[kind]
                self.v[name] = int.from_bytes(payload[pos:pos + n], "little")
                pos += n
        self.times = [int.from_bytes(payload[pos + 4 * i:pos + 4 * i + 4], "little")
                      for i in range(self.v["time_count"])]
        pos += 4 * self.v["time_count"]
        self.name_count, pos = read_var(payload, pos)
        self.names = []
        for _ in range(self.name_count):
            n, pos = read_var(payload, pos)
            self.names.append(bytes(payload[pos:pos + n]))
            pos += n
        assert pos == len(payload), "HEAD parse"
        self.enc = {}  # field -> raw bytes replacing its encoding
        self.trailing = b""

    def copy(self):
        h = Head.__new__(Head)
        h.v = dict(self.v)
        h.times = list(self.times)
        h.name_count = self.name_count
        h.names = list(self.names)
        h.enc = dict(self.enc)
        h.trailing = self.trailing
        return h

    def payload(self):
        out = bytearray()
        for name, kind in HEAD_FIELDS:
            out += self.enc.get(name, enc_field(kind, self.v[name]))
        for t in self.times:
            out += u32(t)
        out += self.enc.get("name_count", var(self.name_count))
        for n in self.names:
            out += var(len(n)) + n
        return bytes(out + self.trailing)


# --- 6.1: GOF payload (its fields up to the sections) ----------------------


class Gof:
    NAMES = ["n", "levels", "clusters", "disp_step", "key_step", "S"]
    # An affine GOF (flags bit 2, format version 2) has two more fields before S.
    AFFINE_NAMES = ["n", "levels", "clusters", "disp_step", "key_step", "blend_radius", "affine_shift", "S"]

    def __init__(self, payload):
        self.flags = payload[0]
        self.names = Gof.AFFINE_NAMES if self.flags & 4 else Gof.NAMES
        pos = 1
        self.v = {}
        for name in self.names:
            self.v[name], pos = read_var(payload, pos)
        self.steps = []
        for _ in range(self.v["S"]):
            s, pos = read_var(payload, pos)
            self.steps.append(s)
        self.blobs = []
        for _ in range(5 if self.flags & 2 else 4):
            n, pos = read_var(payload, pos)
            self.blobs.append(bytes(payload[pos:pos + n]))
            pos += n
        assert pos == len(payload), "GOF parse"
        self.enc = {}
        self.trailing = b""

    def payload(self):
        out = bytearray(u8(self.flags))
        for name in self.names:
            out += self.enc.get(name, var(self.v[name]))
        for i, s in enumerate(self.steps):
            out += self.enc.get("step%d" % i, var(s))
        for i, b in enumerate(self.blobs):
            out += self.enc.get("blob%d" % i, var(len(b))) + b
        return bytes(out + self.trailing)


# --- 2, 12: the container --------------------------------------------------


class Chunk:
    def __init__(self, ctype, payload, role):
        self.type = ctype  # 4 bytes
        self.payload = payload
        self.role = role  # head conn extra gof indx junk
        self.raw = None  # junk: bytes written as they are

    def copy(self):
        c = Chunk(self.type, self.payload, self.role)
        c.raw = self.raw
        return c


def frame_chunk(ctype, payload):
    body = ctype + u64(len(payload)) + payload
    return body + u32(crc32c(body))


def junk(raw):
    c = Chunk(b"", b"", "junk")
    c.raw = raw
    return c


class Golden:
    def __init__(self, name, data):
        self.name = name
        self.data = data
        assert data[:8] == SIG
        index_offset = struct.unpack_from("<Q", data, len(data) - 16)[0]
        self.chunks = []
        at = 8
        while at < len(data) - 16:
            ctype = data[at:at + 4]
            length = struct.unpack_from("<Q", data, at + 4)[0]
            payload = data[at + 12:at + 12 + length]
            if at == 8:
                role = "head"
            elif len(self.chunks) == 1:
                role = "conn"
            elif at == index_offset:
                role = "indx"
            elif ctype == b"GOF ":
                role = "gof"
            else:
                role = "extra"
            self.chunks.append(Chunk(ctype, payload, role))
            at += 16 + length
        assert at == len(data) - 16
        self.head = Head(self.chunks[0].payload)
        indx = self.chunks[-1].payload
        count, pos = read_var(indx, 0)
        self.entries = []  # (first_frame, frames)
        for _ in range(count):
            pos += 8
            ff, pos = read_var(indx, pos)
            fr, pos = read_var(indx, pos)
            self.entries.append((ff, fr))
        out, _ = build(self.chunks, self.entries)
        assert out == data, "rebuilding %s changes it" % name

    def fresh(self):
        return [c.copy() for c in self.chunks]

    def role_index(self, role, k=0):
        return [i for i, c in enumerate(self.chunks) if c.role == role][k]


def index_payload(entries, count=None):
    out = bytearray(var(len(entries) if count is None else count))
    for off, ff, fr in entries:
        out += u64(off) + var(ff) + var(fr)
    return bytes(out)


def build(chunks, frame_entries, indx_hook=None, footer_hook=None):
    """The file of `chunks`; the INDX payload lists the offsets of the chunks
    whose role is gof (indx_hook may rewrite the entries or the payload), the
    footer points at the INDX chunk. Returns (bytes, [(offset, chunk)])."""
    out = bytearray(SIG)
    gof_offsets = []
    placed = []
    indx_at = None
    for c in chunks:
        if c.role == "junk":
            out += c.raw
            continue
        payload = c.payload
        if c.role == "gof":
            gof_offsets.append(len(out))
        if c.role == "indx":
            indx_at = len(out)
            entries = [(o, ff, fr) for o, (ff, fr) in zip(gof_offsets, frame_entries)]
            payload = indx_hook(entries) if indx_hook else index_payload(entries)
        placed.append((len(out), c, len(payload)))
        out += frame_chunk(c.type, payload)
    index_offset = indx_at if indx_at is not None else 0
    footer = u64(index_offset) + u32(crc32c(u64(index_offset))) + b"MCWE"
    if footer_hook:
        footer = footer_hook(footer)
    out += footer
    return bytes(out), placed


def fix_crc_at(data, offset):
    """Recomputes the CRC of the chunk at `offset` in place (bytearray)."""
    length = struct.unpack_from("<Q", data, offset + 4)[0]
    end = offset + 12 + length
    if end + 4 <= len(data):
        data[end:end + 4] = u32(crc32c(bytes(data[offset:end])))


# --- the mutations ---------------------------------------------------------


def mutations(goldens):
    """Yields (label, bytes) deterministically."""
    rng = random.Random(20260315)
    for gi, g in enumerate(goldens):
        base, placed = build(g.chunks, g.entries)
        nm = g.name
        H = g.head
        V, F, T = H.v["V"], H.v["F"], H.v["T"]

        def with_head(h, label):
            ch = g.fresh()
            ch[0].payload = h.payload()
            return label, build(ch, g.entries)[0]

        # A. flipped bytes, the chunk's CRC made right again.
        for k in range(26):
            off, c, length = rng.choice(placed)
            if length == 0:
                continue
            p = rng.randrange(length)
            mask = rng.choice([0x01, 0x80, 0xFF, rng.randrange(1, 256)])
            d = bytearray(base)
            d[off + 12 + p] ^= mask
            fix_crc_at(d, off)
            yield "%s: flip %s payload byte %d ^0x%02x, CRC fixed" % (nm, c.type.decode(), p, mask), bytes(d)
        # ... and without the CRC fixed, and in the framing.
        for k in range(3):
            off, c, length = rng.choice(placed)
            p = rng.randrange(length + 16)
            d = bytearray(base)
            d[off + p] ^= 0x10
            yield "%s: flip %s chunk byte %d, CRC not fixed" % (nm, c.type.decode(), p), bytes(d)
        for off, c, length in placed[:1] + placed[-1:]:
            d = bytearray(base)
            d[off + 4] ^= 0x01  # length field
            fix_crc_at(d, off)
            yield "%s: %s length ^1, CRC at the new end" % (nm, c.type.decode()), bytes(d)

        # Footer and signature.
        d = bytearray(base)
        d[-1] ^= 1
        yield nm + ": footer magic", bytes(d)
        d = bytearray(base)
        d[-9] ^= 1
        yield nm + ": footer CRC", bytes(d)
        for delta in (-1, 1, -16):
            idx = placed[-1][0] + delta
            yield "%s: footer index_offset %+d" % (nm, delta), build(
                g.chunks, g.entries, footer_hook=lambda f, i=idx: u64(i) + u32(crc32c(u64(i))) + b"MCWE")[0]
        if gi < 2:
            d = bytearray(base)
            d[0] ^= 0x80
            yield nm + ": signature", bytes(d)
            yield nm + ": truncated by 1", base[:-1]
            yield nm + ": one byte after the footer", base + b"\0"
            yield nm + ": file of the signature only", base[:8]

        # C. bytes between chunks, index and footer rewritten.
        xtra = b"XTRA"
        positions = list(range(2, len(g.chunks) + 1))  # insert before chunk i (after CONN ..)
        for i in positions:
            before = g.chunks[i].role if i < len(g.chunks) else "footer"
            after = g.chunks[i - 1].role
            where = "between %s and %s" % (after, before)
            if i == len(g.chunks) or rng.random() < 0.5 or before in ("indx",) or after in ("conn",):
                for k in (1, 16):
                    ch = g.fresh()
                    ch.insert(i, junk(bytes(rng.randrange(256) for _ in range(k)) if k > 1 else b"\0"))
                    yield "%s: %d bytes %s" % (nm, k, where), build(ch, g.entries)[0]
                ch = g.fresh()
                ch.insert(i, Chunk(xtra, b"x" * rng.randrange(0, 9), "extra"))
                yield "%s: unknown chunk XTRA %s" % (nm, where), build(ch, g.entries)[0]
        # Removed bytes: the CRC of the chunk before a boundary, the META chunk.
        for i in (1, g.role_index("gof", 0), len(g.chunks) - 2):
            cut = rng.choice((1, 2, 4))
            what = g.chunks[i].type.decode()
            if g.chunks[i].role == "gof":
                which = [j for j, c in enumerate(g.chunks) if c.role == "gof"].index(i)
                yield "%s: last %d bytes of GOF %d removed" % (nm, cut, which), _shifted_gof(g, i, cut)
                continue
            ch = g.fresh()
            ch[i] = junk(frame_chunk(ch[i].type, ch[i].payload)[:-cut])
            yield "%s: last %d bytes of %s removed" % (nm, cut, what), build(ch, g.entries)[0]
        extras = [i for i, c in enumerate(g.chunks) if c.role == "extra"]
        for i in extras:
            ch = g.fresh()
            del ch[i]
            yield "%s: %s chunk removed" % (nm, g.chunks[i].type.decode()), build(ch, g.entries)[0]
        gofs = [i for i, c in enumerate(g.chunks) if c.role == "gof"]
        if len(gofs) > 1:
            ch = g.fresh()
            del ch[gofs[-1]]
            yield nm + ": last GOF removed", build(ch, g.entries)[0]
            ch = g.fresh()
            ch[gofs[0]], ch[gofs[1]] = ch[gofs[1]], ch[gofs[0]]
            yield nm + ": GOF 0 and 1 swapped", build(ch, g.entries)[0]
            # GOF 1 listed at a copy of itself placed after GOF 2's end: gap
            ch = g.fresh()
            ch.insert(gofs[1], junk(frame_chunk(b"GOF ", g.chunks[gofs[1]].payload)))
            yield nm + ": a copy of GOF 1 before it, unlisted", build(ch, g.entries)[0]

        # D. retyped chunks (CRC fixed) and duplicated chunks in the extra region.
        types = [b"HEAD", b"CONN", b"META", b"GOF ", b"INDX", b"XTRA", b"meta", b"\0\0\0\0"]
        for i, c in enumerate(g.chunks):
            if c.role == "gof" and i not in (gofs[0], gofs[-1]):
                continue
            for t in types:
                if t == c.type or (gi % 2 and t in (b"meta", b"\0\0\0\0")):
                    continue
                if c.role in ("head", "conn", "indx") and t not in (b"META", b"XTRA", b"GOF "):
                    continue
                ch = g.fresh()
                ch[i].type = t
                yield "%s: %s retyped %r" % (nm, c.type.decode(), t.decode()), build(ch, g.entries)[0]
        for src in ("head", "conn", "gof", "indx", "extra"):
            if src == "extra" and not extras:
                continue
            s = g.chunks[g.role_index(src)]
            payload = s.payload
            if src == "indx":
                payload = index_payload([(0, ff, fr) for ff, fr in g.entries])
            at = g.role_index("gof", 0)
            ch = g.fresh()
            ch.insert(at, Chunk(s.type, payload, "extra"))
            yield "%s: a copy of %s in the extra region" % (nm, s.type.decode()), build(ch, g.entries)[0]

        # E. HEAD fields.
        corners = H.v["corners"]
        faces = H.v["faces"]
        head_cases = [
            ("version", 0), ("version", 2), ("V", 0), ("V", 1 << 26 | 1), ("V", V + 1), ("F", 0),
            ("F", (1 << 31) + 1), ("F", F + 1), ("T", 0), ("T", 257), ("scheme", 3),
            ("scheme", (H.v["scheme"] + 1) % 3), ("levels", 8), ("levels", 9), ("levels", 16),
            ("levels", 17), ("levels", 2), ("compensation", 3), ("compensation", 0),
            ("predictor", 2), ("predictor", 1 - H.v["predictor"]), ("target", 4), ("target", 3),
            ("target_value", F64_NAN), ("target_value", F64_INF), ("target_value", F64_NEG_INF),
            ("target_value", f64bits(-1.0)), ("target_value", F64_NEG_ZERO),
            ("target_value", F64_MIN_SUB | F64_NEG_ZERO), ("target_value", f64bits(1e308)),
            ("target_value", 0), ("step", 0), ("step", H.v["step"] ^ F64_NEG_ZERO), ("step", F64_NAN),
            ("step", F64_INF), ("step", F64_MIN_SUB), ("step", f64bits(2 * struct.unpack("<d", u64(H.v["step"]))[0])),
            ("origin0", F64_NAN), ("origin1", F64_INF), ("origin2", F64_NEG_INF), ("origin0", f64bits(1e300)),
            ("faces", corners // 3 + 1), ("faces", faces + 1), ("faces", max(faces - 1, 0)), ("faces", 0),
            ("corners", 1 << 32), ("corners", (1 << 32) - 1), ("corners", corners + 1),
            ("corners", (1 << 64) - 1), ("format", 5), ("format", 0), ("format", 4),
            ("frame_rate", F64_NAN), ("frame_rate", F64_INF), ("frame_rate", f64bits(-1.0)),
            ("frame_rate", F64_NEG_ZERO), ("frame_rate", f64bits(24.0)), ("frame_rate", F64_NEG_INF),
            ("pc2_start", F32_NAN), ("pc2_start", F32_INF), ("pc2_start", F32_NEG_INF),
            ("pc2_start", f32bits(-5.0)), ("pc2_rate", F32_NAN), ("pc2_rate", F32_INF), ("pc2_rate", 0),
        ]
        # All on two files, a sample on the others.
        if gi not in (0, 5):
            head_cases = rng.sample(head_cases, 12)
        for field, value in head_cases:
            h = H.copy()
            h.v[field] = value
            yield with_head(h, "%s: HEAD %s = %#x" % (nm, field, value))
        # frame times
        if gi in (0, 6):
            for label, times in (("finite", [f32bits(i / 30) for i in range(F)]),
                                 ("one NaN", [f32bits(i / 30) for i in range(F - 1)] + [F32_NAN]),
                                 ("one inf", [F32_INF] + [f32bits(i / 30) for i in range(1, F)]),
                                 ("one -inf", [F32_NEG_INF] * F), ("one short", [0] * (F - 1)),
                                 ("count 1", [0])):
                h = H.copy()
                h.times = times
                h.v["time_count"] = F if label == "one short" else len(times)
                yield with_head(h, "%s: HEAD frame times %s" % (nm, label))
        # frame names
        if H.names:
            for label, bad in (("'.'", b"."), ("'..'", b".."), ("'a/b'", b"a/b"), ("'a\\b'", b"a\\b"),
                               ("NUL", b"a\0b"), ("empty", b""), ("256 bytes", b"n" * 256),
                               ("255 bytes", b"n" * 255), ("'...'", b"...")):
                h = H.copy()
                h.names[rng.randrange(len(h.names))] = bad
                yield with_head(h, "%s: HEAD frame name %s" % (nm, label))
            h = H.copy()
            h.names = []
            h.name_count = 0
            yield with_head(h, nm + ": HEAD names removed")
            h = H.copy()
            h.names = h.names[:-1]
            yield with_head(h, nm + ": HEAD one name short")
        elif gi in (1, 6):
            h = H.copy()
            h.names = [b"f%03d" % i for i in range(F)]
            h.name_count = F
            yield with_head(h, nm + ": HEAD names added")
        h = H.copy()
        h.trailing = b"\0"
        yield with_head(h, nm + ": HEAD trailing byte")
        # over-long and non-minimal varints in HEAD
        var_fields = ["V", "F", "T", "levels", "faces", "corners", "time_count", "name_count"]
        for field in var_fields if gi in (0, 6) else rng.sample(var_fields, 3):
            val = H.name_count if field == "name_count" else H.v[field]
            for label, enc in varint_variants(val):
                h = H.copy()
                h.enc[field] = enc
                yield with_head(h, "%s: HEAD %s %s" % (nm, field, label))

        # F. GOF fields.
        for which in (0, len(gofs) - 1) if len(gofs) > 1 else (0,):
            gi_chunk = gofs[which]
            G0 = Gof(g.chunks[gi_chunk].payload)

            def with_gof(gof, label, gi_chunk=gi_chunk):
                ch = g.fresh()
                ch[gi_chunk].payload = gof.payload()
                return label, build(ch, g.entries)[0]

            def gcopy(gi_chunk=gi_chunk):
                return Gof(g.chunks[gi_chunk].payload)

            tag = "%s: GOF %d" % (nm, which)
            for bit in (0x04, 0x80, 0x01):
                x = gcopy()
                x.flags ^= bit
                yield with_gof(x, "%s flags ^0x%02x" % (tag, bit))
            x = gcopy()
            if x.flags & 2:
                x.flags &= ~2
                x.blobs = x.blobs[:4]
                yield with_gof(x, tag + " corrections removed with their flag")
                x = gcopy()
                x.flags &= ~2
                yield with_gof(x, tag + " corrections flag cleared, blob kept")
                x = gcopy()
                x.blobs[4] = b""
                yield with_gof(x, tag + " corrections blob emptied, flag kept")
                x = gcopy()
                x.blobs[4] = bytes([x.blobs[4][0] ^ 3]) + x.blobs[4][1:]
                yield with_gof(x, tag + " corrections kind ^3")
            else:
                x.flags |= 2
                x.blobs.append(b"")
                yield with_gof(x, tag + " corrections flag with an empty blob")
            for field, value in (("n", G0.v["n"] + 1), ("n", 0), ("levels", G0.v["levels"] + 1),
                                 ("levels", 17), ("clusters", 0), ("clusters", V + 1),
                                 ("disp_step", 0), ("disp_step", (1 << 30) + 1), ("disp_step", 1 << 30),
                                 ("key_step", 0), ("key_step", (1 << 30) + 1), ("key_step", G0.v["key_step"] + 1),
                                 ("S", G0.v["S"] + 1), ("blend_radius", 8), ("blend_radius", 0),
                                 ("affine_shift", 25), ("affine_shift", 0)):
                x = gcopy()
                if field not in x.v:
                    continue
                x.v[field] = value
                if field == "S" and value > len(x.steps):
                    x.steps.append(1)
                yield with_gof(x, "%s %s = %d" % (tag, field, value))
            if G0.steps:
                for value in (0, (1 << 30) + 1, G0.steps[0] + 1):
                    x = gcopy()
                    x.steps[0] = value
                    yield with_gof(x, "%s step 0 = %d" % (tag, value))
            x = gcopy()
            x.trailing = b"\0"
            yield with_gof(x, tag + " trailing byte")
            if G0.v["clusters"] == 1:
                x = gcopy()
                x.blobs[1] = b"\x55\xaa\x01"
                yield with_gof(x, tag + " labels bytes with one cluster")
            for b, bname in ((0, "key frame"), (2, "displacements"), (3, "coefficients")):
                for cut in (1, 4, 5, 9):
                    x = gcopy()
                    if len(x.blobs[b]) < cut:
                        continue
                    x.blobs[b] = x.blobs[b][:-cut]
                    yield with_gof(x, "%s %s section %d bytes shorter" % (tag, bname, cut))
                x = gcopy()
                x.blobs[b] = x.blobs[b] + b"\0\0"
                yield with_gof(x, "%s %s section 2 bytes longer" % (tag, bname))
            fields = Gof.NAMES + ["step0", "blob0", "blob3"]
            for field in fields if which == 0 and gi in (0, 3) else rng.sample(fields, 2):
                if field == "step0" and not G0.steps:
                    continue
                val = (G0.steps[0] if field == "step0" else len(G0.blobs[int(field[4])])
                       if field.startswith("blob") else G0.v[field])
                for label, enc in varint_variants(val):
                    x = gcopy()
                    x.enc[field] = enc
                    yield with_gof(x, "%s %s %s" % (tag, field, label))

        # G. INDX.
        def with_index(hook, label):
            return label, build(g.chunks, g.entries, indx_hook=hook)[0]

        yield with_index(lambda e: index_payload(e + [(e[-1][0], e[-1][1] + T, 1)]), nm + ": INDX one entry more")
        yield with_index(lambda e: index_payload(e, len(e) + 1), nm + ": INDX count + 1")
        yield with_index(lambda e: index_payload(e, 1 << 40), nm + ": INDX count 2^40")
        yield with_index(lambda e: index_payload(e) + b"\0", nm + ": INDX trailing byte")
        for k in sorted({0, len(g.entries) - 1}):
            for delta in (-1, 1, 16):
                yield with_index(lambda e, k=k, d=delta: index_payload(
                    [(o + (d if j == k else 0), ff, fr) for j, (o, ff, fr) in enumerate(e)]),
                    "%s: INDX offset %d %+d" % (nm, k, delta))
            yield with_index(lambda e, k=k: index_payload(
                [(o, ff + (1 if j == k else 0), fr) for j, (o, ff, fr) in enumerate(e)]),
                "%s: INDX first_frame %d + 1" % (nm, k))
            yield with_index(lambda e, k=k: index_payload(
                [(o, ff, fr + (1 if j == k else 0)) for j, (o, ff, fr) in enumerate(e)]),
                "%s: INDX frames %d + 1" % (nm, k))
        if gi in (0, 7):
            for label, enc in varint_variants(g.entries[0][1] if gi else g.entries[-1][0]):
                def hook(e, enc=enc):
                    out = bytearray(var(len(e)))
                    for j, (o, ff, fr) in enumerate(e):
                        out += u64(o) + (enc if j == len(e) - 1 else var(ff)) + var(fr)
                    return bytes(out)
                yield with_index(hook, "%s: INDX last first_frame %s" % (nm, label))
            for label, enc in varint_variants(len(g.entries)):
                yield with_index(lambda e, enc=enc: enc + index_payload(e)[1:], "%s: INDX count %s" % (nm, label))

        # H. META.
        if extras and gi in (0, 2, 7):
            mi = extras[0]
            meta = g.chunks[mi].payload
            count, pos = read_var(meta, 0)
            rest = meta[pos:]

            def with_meta(payload, label, extra_copy=False):
                ch = g.fresh()
                ch[mi].payload = payload
                if extra_copy:
                    ch.insert(mi + 1, Chunk(b"META", payload, "extra"))
                return label, build(ch, g.entries)[0]

            yield with_meta(var(count + 1) + rest, nm + ": META count + 1")
            yield with_meta(var(len(meta)) + rest, nm + ": META count = payload size")
            yield with_meta(var(count) + rest + b"\0", nm + ": META trailing byte")
            yield with_meta(var(count + 1) + rest + var(1) + b"k" + var(0), nm + ": META a pair more")
            yield with_meta(var(count + 1) + rest + var(7) + b"encoder" + var(1) + b"x",
                            nm + ": META key repeated")
            yield with_meta(var(count + 1) + rest + var(1) + b"k" + var(9), nm + ": META value outside")
            yield with_meta(meta, nm + ": two META chunks", extra_copy=True)
            yield with_meta(var(0), nm + ": META empty")
            for label, enc in varint_variants(count):
                yield with_meta(enc + rest, "%s: META count %s" % (nm, label))


def _shifted_gof(g, i, cut):
    """GOF chunk i with its last `cut` bytes removed; the index and footer
    point at the chunks where they now are."""
    ch = g.fresh()
    whole = frame_chunk(ch[i].type, ch[i].payload)
    # A gof-role chunk with a raw image: build it by hand.
    out = bytearray(SIG)
    gof_offsets = []
    indx_at = 0
    for j, c in enumerate(ch):
        if c.role == "gof":
            gof_offsets.append(len(out))
        if j == i:
            out += whole[:-cut]
            continue
        if c.role == "indx":
            indx_at = len(out)
            entries = [(o, ff, fr) for o, (ff, fr) in zip(gof_offsets, g.entries)]
            out += frame_chunk(c.type, index_payload(entries))
            continue
        out += frame_chunk(c.type, c.payload)
    out += u64(indx_at) + u32(crc32c(u64(indx_at))) + b"MCWE"
    return bytes(out)


def varint_variants(val):
    """Encodings of `val`: non-minimal ones (valid) and 10-byte and 11-byte ones."""
    out = [("as 2 bytes", var(val, width=max(2, len(var(val)) + 1)))]
    if val < (1 << 63):
        ten = var(val, width=10)
        out.append(("as 10 bytes", ten))
        out.append(("as 10 bytes, 10th byte 0x01 (bit 63)", ten[:9] + b"\x01"))
        out.append(("as 10 bytes, 10th byte 0x02 (bit 64)", ten[:9] + b"\x02"))
        out.append(("as 10 bytes, 10th byte 0x40", ten[:9] + b"\x40"))
        out.append(("as 11 bytes", ten[:9] + b"\x80\x00"))
    return out


# --- running ---------------------------------------------------------------


def run(cmd):
    try:
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=TIMEOUT_S)
        return p.returncode, (p.stderr or p.stdout).decode("utf-8", "replace").strip().splitlines()[-1:] or [""]
    except subprocess.TimeoutExpired:
        return "timeout", ["timed out"]
    except OSError as e:  # e.g. the program being relinked meanwhile
        return "error", ["cannot run %s: %s" % (cmd[0], e)]


def check(mcw, spec, work, k, label, data):
    d = os.path.join(work, "m%04d" % k)
    os.mkdir(d)
    path = os.path.join(d, "in.mcw")
    with open(path, "wb") as f:
        f.write(data)
    pc2 = os.path.join(d, "out.pc2")
    raw = os.path.join(d, "spec.f32")
    rc_m, msg_m = run([mcw, "decode", path, "-o", pc2, "--force", "-q", "--threads", "1"])
    rc_s, msg_s = run([spec, "--raw", path, raw])
    result = {"k": k, "label": label, "mcw": (rc_m, msg_m[0]), "spec": (rc_s, msg_s[0])}
    bad = lambda rc: isinstance(rc, str) or rc < 0 or rc >= 128  # timeout, no start, a signal
    if bad(rc_m) or bad(rc_s):
        result["verdict"] = "crash"
    elif (rc_m == 0) != (rc_s == 0):
        result["verdict"] = "disagree"
    elif rc_m != 0:
        result["verdict"] = "refused"
    else:
        with open(pc2, "rb") as f:
            got_m = f.read()[32:]
        with open(raw, "rb") as f:
            got_s = f.read()
        result["verdict"] = "accepted" if got_m == got_s else "differ"
    if result["verdict"] in ("refused", "accepted"):
        shutil.rmtree(d)
    return result


def kind_of(label):
    """The kind of a mutation: its label without the file name and numbers."""
    return re.sub(r"[-+]?(0x)?[0-9a-f]*[0-9][0-9a-f]*", "#", label.split(": ", 1)[1])


def sample(cases, budget):
    """Drops duplicate files, then takes the mutations of each kind in turn
    (round robin over the kinds, in a fixed shuffled order within each; six
    at a time of the byte flips) until `budget` are taken, so that every kind
    is kept and the common ones are thinned out."""
    seen = set()
    kinds = {}
    for label, data in cases:
        if data in seen:
            continue
        seen.add(data)
        kinds.setdefault(kind_of(label), []).append((label, data))
    rng = random.Random(7)
    queues = []
    for k in sorted(kinds):
        rng.shuffle(kinds[k])
        # random byte flips test the decoding itself: six of them a round
        queues.append((6 if k.startswith("flip") and "CRC fixed" in k else 1, kinds[k]))
    taken = []
    while len(taken) < budget and any(q for _, q in queues):
        for share, q in queues:
            for _ in range(share):
                if q and len(taken) < budget:
                    taken.append(q.pop())
    return taken


def main(argv):
    args = [a for a in argv[1:] if not a.startswith("-")]
    verbose = "-v" in argv
    keep = None
    budget = 420
    if "--all" in argv:
        budget = 1 << 30
    if "--keep" in argv:
        keep = argv[argv.index("--keep") + 1]
        args.remove(keep)
    if len(args) != 3:
        print(__doc__)
        return 2
    mcw, spec, golden_dir = args
    names = sorted(n[:-4] for n in os.listdir(golden_dir) if n.endswith(".mcw"))
    goldens = []
    for n in names:
        with open(os.path.join(golden_dir, n + ".mcw"), "rb") as f:
            goldens.append(Golden(n, f.read()))
    cases = list(mutations(goldens))
    unique = sample(cases, budget)
    work = keep or tempfile.mkdtemp(prefix="mcw-mutations-")
    os.makedirs(work, exist_ok=True)
    jobs = max(1, min(4, os.cpu_count() or 1))
    with concurrent.futures.ThreadPoolExecutor(jobs) as pool:
        results = list(pool.map(lambda a: check(mcw, spec, work, *a),
                                [(k, l, d) for k, (l, d) in enumerate(unique)]))
    counts = {}
    for r in results:
        counts[r["verdict"]] = counts.get(r["verdict"], 0) + 1
        if verbose:
            print("%-8s %s | mcw %s | spec %s" % (r["verdict"], r["label"], r["mcw"], r["spec"]))
    failures = [r for r in results if r["verdict"] not in ("refused", "accepted")]
    print("%d mutations (of %d generated) of %d golden files: %d refused by both, %d accepted by both "
          "with the same frames, %d disagreements" % (len(unique), len(cases), len(goldens),
                                                      counts.get("refused", 0), counts.get("accepted", 0),
                                                      len(failures)))
    for r in failures:
        print("  %s: %s\n      mcw  rc=%s %s\n      spec rc=%s %s\n      file %s" % (
            r["verdict"].upper(), r["label"], r["mcw"][0], r["mcw"][1], r["spec"][0], r["spec"][1],
            os.path.join(work, "m%04d" % r["k"], "in.mcw")))
    if not failures and not keep:
        shutil.rmtree(work, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
