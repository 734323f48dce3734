#!/usr/bin/env python3
# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
"""Every JSON output of mcw and mcwd against docs/json.md.

   json_names_test.py MCW MCWD TESTDATA_DIR DOCS_JSON_MD

Runs encode, decode, info, eval, info --backends, batch --report and mcwd
(report, reason, JSON log) on the bundled fox, and checks that each object
has exactly the fields its section of docs/json.md lists, in that order,
each of the type the table of fields gives (null only where it says T?).
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

TYPES = {
    "string": (str,),
    "integer": (int,),
    "number": (int, float),
    "boolean": (bool,),
    "object": (dict,),
    "array": (list,),
}


def parse_doc(path):
    """(field -> (type, nullable), object name -> [fields])."""
    text = open(path, encoding="utf-8").read()
    fields = {}
    for m in re.finditer(r"^\| `(\w+)` \| (\w+)(\??) \|", text, re.M):
        name, typ, nullable = m.group(1), m.group(2), m.group(3) == "?"
        if typ not in TYPES:
            raise SystemExit(f"{path}: field {name}: unknown type {typ}")
        if name in fields:
            raise SystemExit(f"{path}: field {name} is listed twice")
        fields[name] = (typ, nullable)
    objects = {}
    current = None
    for line in text.splitlines():
        h = re.match(r"^### (\S+/\d+)$", line)
        if h:
            current = h.group(1)
        n = re.match(r"^\*(\w+)\*", line)
        if n:
            current = n.group(1)
        if line.startswith("`backends` is an array of objects"):
            current = "backends"
        f = re.search(r"[Ff]ields: (`.*`)\s*$", line)
        if f and current:
            objects[current] = re.findall(r"`(\w+)`", f.group(1))
            current = None
    return fields, objects


class Checker:
    def __init__(self, doc):
        self.fields, self.objects = parse_doc(doc)
        self.errors = []
        self.checked = set()

    def value(self, where, key, v):
        if key not in self.fields:
            self.errors.append(f"{where}: field '{key}' is not in docs/json.md")
            return
        typ, nullable = self.fields[key]
        if v is None:
            if not nullable:
                self.errors.append(f"{where}: '{key}' is null, but docs/json.md gives it as {typ}")
            return
        ok = isinstance(v, TYPES[typ]) and not (typ in ("integer", "number") and isinstance(v, bool))
        if not ok:
            self.errors.append(f"{where}: '{key}' is {type(v).__name__} {v!r}, docs/json.md says {typ}")

    def object(self, where, name, obj):
        """obj must have exactly the fields of `name`, in order."""
        self.checked.add(name)
        want = self.objects.get(name)
        if want is None:
            self.errors.append(f"{where}: no section for {name} in docs/json.md")
            return
        got = list(obj.keys())
        if got != want:
            self.errors.append(f"{where}: fields {got}\n    docs/json.md lists {want}")
        for k, v in obj.items():
            self.value(where, k, v)
        if "parts" in obj and isinstance(obj["parts"], dict):
            self.object(where + ".parts", "parts", obj["parts"])
        if isinstance(obj.get("stored_attributes"), dict):
            self.object(where + ".stored_attributes", "stored_attributes", obj["stored_attributes"])
        for i, g in enumerate(obj.get("gof_list") or []):
            self.object(f"{where}.gof_list[{i}]", "gof_list", g)
        for i, b in enumerate(obj.get("backends") or []):
            self.object(f"{where}.backends[{i}]", "backends", b)
        for nested in ("scene_list", "mesh_list", "skin_list", "clip_list"):
            for i, x in enumerate(obj.get(nested) or []):
                self.object(f"{where}.{nested}[{i}]", nested, x)
        if isinstance(obj.get("metadata"), dict):
            for k, v in obj["metadata"].items():
                if not isinstance(v, str):
                    self.errors.append(f"{where}.metadata: '{k}' is {v!r}, every metadata value is a string")

    def document(self, where, obj):
        """A top-level object: its schema names the section."""
        schema = obj.get("schema")
        if not isinstance(schema, str):
            self.errors.append(f"{where}: no schema field: {obj}")
            return
        self.object(where, schema, obj)

    def log_line(self, where, obj):
        keys = list(obj.keys())
        if keys[:2] != ["time", "event"]:
            self.errors.append(f"{where}: a log line starts with time and event: {keys}")
        for k, v in obj.items():
            self.value(where, k, v)


def run(args, **kw):
    r = subprocess.run(args, capture_output=True, text=True, **kw)
    return r


def tiny_gltf(path):
    """A 4-vertex glTF (one quad, its buffer a data URI) with two clips that
    slide it along x: "walk" (1 s) and "run" (0.5 s), and an unused skin."""
    import base64
    import struct
    pos = struct.pack("<12f", 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0)
    idx = struct.pack("<6H", 0, 1, 2, 0, 2, 3)
    times = struct.pack("<2f", 0, 1) + struct.pack("<2f", 0, 0.5)
    moves = struct.pack("<6f", 0, 0, 0, 2, 0, 0)
    data = pos + idx + times + moves
    uri = "data:application/octet-stream;base64," + base64.b64encode(data).decode()
    views = [(0, 48), (48, 12), (60, 8), (68, 8), (76, 24)]
    doc = {
        "asset": {"version": "2.0", "generator": "json_names_test"},
        "buffers": [{"uri": uri, "byteLength": len(data)}],
        "bufferViews": [{"buffer": 0, "byteOffset": o, "byteLength": n} for o, n in views],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"},
            {"bufferView": 2, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0], "max": [1]},
            {"bufferView": 3, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0], "max": [0.5]},
            {"bufferView": 4, "componentType": 5126, "count": 2, "type": "VEC3"},
        ],
        "meshes": [{"name": "quad", "primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "nodes": [{"mesh": 0, "name": "q"}],
        "skins": [{"name": "rig", "joints": [0]}],  # listed by info (no node uses it)
        "scenes": [{"name": "main", "nodes": [0]}],
        "scene": 0,
        "animations": [
            {"name": name, "samplers": [{"input": inp, "output": 4}],
             "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}]}
            for name, inp in (("walk", 2), ("run", 3))
        ],
    }
    with open(path, "w") as f:
        json.dump(doc, f)


def one_json(where, r):
    if r.returncode != 0:
        raise SystemExit(f"{where}: exit {r.returncode}: {r.stderr}")
    lines = [l for l in r.stdout.splitlines() if l.strip()]
    if len(lines) != 1:
        raise SystemExit(f"{where}: expected one JSON line, got: {r.stdout!r}")
    return json.loads(lines[0])


def main():
    mcw, mcwd, data, doc = sys.argv[1:5]
    c = Checker(doc)
    tmp = tempfile.mkdtemp(prefix="json-names-")
    try:
        pc2, obj = os.path.join(data, "fox.pc2"), os.path.join(data, "fox.obj")
        a, b = os.path.join(tmp, "a.mcw"), os.path.join(tmp, "b.mcw")
        # encode: a KG target and a lossless one (its target_value is null)
        c.document("encode --kg", one_json("encode", run([mcw, "encode", pc2, "-o", a, "--kg", "0.5", "--gof", "16",
                                                           "--meta", "shot=sq010", "--json"])))
        c.document("encode --lossless", one_json("encode", run([mcw, "encode", pc2, "-o", b, "--lossless", "--gof", "16",
                                                                 "--json"])))
        # info of both; decode; eval; backends
        ia = one_json("info", run([mcw, "info", a, "--json"]))
        c.document("info", ia)
        if ia.get("target_value") is None or ia.get("metadata", {}).get("shot") != "sq010":
            c.errors.append(f"info: target_value or metadata wrong: {ia}")
        ib = one_json("info", run([mcw, "info", b, "--json"]))
        c.document("info --lossless", ib)
        if ib.get("target_value") is not None:
            c.errors.append("info of a lossless file: target_value must be null")
        dec = os.path.join(tmp, "a.pc2")
        c.document("decode", one_json("decode", run([mcw, "decode", a, "-o", dec, "--json"])))
        c.document("eval", one_json("eval", run([mcw, "eval", pc2, a, "--mesh", obj, "--json"])))
        c.document("info --backends", one_json("backends", run([mcw, "info", "--backends", "--json"])))

        # a glTF: info lists it (mcw.gltf/1); encode --clip all makes one .mcw per clip
        gl = os.path.join(tmp, "quad.gltf")
        tiny_gltf(gl)
        gi = one_json("info glTF", run([mcw, "info", gl, "--json"]))
        c.document("info glTF", gi)
        clips = [(x.get("name"), x.get("frames")) for x in gi.get("clip_list", [])]
        if clips != [("walk", 31), ("run", 16)]:
            c.errors.append(f"info glTF: clips {clips}, expected walk 31 frames and run 16")
        r = run([mcw, "encode", gl, "--clip", "all", "-o", os.path.join(tmp, "quad.mcw"), "--gof", "16", "--json"])
        if r.returncode != 0:
            raise SystemExit(f"encode --clip all: exit {r.returncode}: {r.stderr}")
        lines = [json.loads(l) for l in r.stdout.splitlines() if l.strip()]
        for i, o in enumerate(lines):
            c.document(f"encode --clip all line {i + 1}", o)
        got = [(o.get("clip"), os.path.basename(o.get("output", "")), o.get("frames")) for o in lines]
        if got != [("walk", "quad.walk.mcw", 31), ("run", "quad.run.mcw", 16)]:
            c.errors.append(f"encode --clip all: {got}")
        # an OBJ frame folder with UVs, normals and groups: info lists what is stored
        frames = os.path.join(tmp, "frames")
        os.makedirs(frames)
        for i, z in enumerate(("0", "0.5")):
            with open(os.path.join(frames, f"{i + 1:04d}.obj"), "w") as f:
                f.write(f"mtllib m.mtl\nv 0 0 {z}\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\n"
                        "g a\nusemtl red\ns 1\nf 1/1/1 2/2/1 3/3/1\ng b\nf 1/1/1 3/3/1 4//1\n")
        attr = os.path.join(tmp, "attr.mcw")
        ea = one_json("encode", run([mcw, "encode", frames, "-o", attr, "--attributes-bits", "12", "--json"]))
        c.document("encode of OBJ frames with attributes", ea)
        ic = one_json("info", run([mcw, "info", attr, "--json"]))
        c.document("info with attributes", ic)
        sa = ic.get("stored_attributes") or {}
        if (sa.get("uvs"), sa.get("uv_corners"), sa.get("uv_bits"), sa.get("normals"), sa.get("groups")) != (3, 5, 12, 1, 2):
            c.errors.append(f"info: stored_attributes wrong: {sa}")
        if ic.get("format_minor") != 2 or not ea["parts"].get("attributes"):
            c.errors.append(f"a file with attributes is format 1.2 and counts their bytes: {ic}")
        if ia.get("stored_attributes") is not None:
            c.errors.append("info of a file without attributes: stored_attributes must be null")

        # batch: one input done, then skipped; a bad one
        src = os.path.join(tmp, "src")
        os.makedirs(src)
        shutil.copy(pc2, os.path.join(src, "fox.pc2"))
        shutil.copy(obj, os.path.join(src, "fox.obj"))
        with open(os.path.join(src, "bad.pc2"), "wb") as f:
            f.write(b"not a point cache")
        report = os.path.join(tmp, "report.jsonl")
        out = os.path.join(tmp, "out")
        os.makedirs(out)
        for _ in range(2):
            run([mcw, "batch", os.path.join(src, "fox.pc2"), os.path.join(src, "bad.pc2"), "--out", out,
                 "--report", report, "--kg", "1", "--gof", "16", "--quiet"])
        statuses = []
        for i, line in enumerate(open(report)):
            o = json.loads(line)
            statuses.append(o.get("status"))
            c.document(f"batch report line {i + 1}", o)
        if sorted(statuses) != ["bad", "bad", "done", "skipped"]:
            c.errors.append(f"batch: expected done, skipped and two bad lines, got {statuses}")

        # mcwd: an archive (report), a bad input (reason), the JSON log
        win, wout = os.path.join(tmp, "in"), os.path.join(tmp, "wout")
        os.makedirs(win)
        os.makedirs(wout)
        shutil.copy(pc2, os.path.join(win, "fox.pc2"))
        shutil.copy(obj, os.path.join(win, "fox.obj"))
        with open(os.path.join(win, "bad.pc2"), "wb") as f:
            f.write(b"not a point cache")
        shutil.copy(obj, os.path.join(win, "bad.obj"))
        r = run([mcwd, "--log-json", "watch", win, "--out", wout, "--kg", "1", "--stable-seconds", "0.2",
                 "--threads", "1", "--once"], timeout=120)
        if r.returncode != 0:
            raise SystemExit(f"mcwd: exit {r.returncode}: {r.stderr}")
        events = []
        for i, line in enumerate(r.stderr.splitlines()):
            o = json.loads(line)
            events.append(o.get("event"))
            c.log_line(f"mcwd log line {i + 1} ({o.get('event')})", o)
        for want in ("claimed", "archived", "failed"):
            if want not in events:
                c.errors.append(f"mcwd log: no '{want}' event in {events}")
        c.document("mcwd report", json.load(open(os.path.join(wout, "fox.json"))))
        c.document("mcwd reason", json.load(open(os.path.join(win, "failed", "bad.reason.json"))))

        for name in c.objects:
            if name not in c.checked:
                c.errors.append(f"docs/json.md lists {name}, but no output of this test has it")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if c.errors:
        print("json_names_test: %d problem(s):" % len(c.errors))
        for e in c.errors:
            print("  " + e)
        return 1
    print("json_names_test: every output matches docs/json.md (%d fields, %d objects)" %
          (len(c.fields), len(c.objects)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
