# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
"""The `mcw` Python module (python/mcw_module.cc) with the system Python and numpy.

    PYTHONPATH=build/python python3 mcw_test.py SAMPLE_DIR JSON_MD

SAMPLE_DIR holds fox.pc2 and fox.obj (tests/data); JSON_MD is docs/json.md,
whose field lists the dicts' keys must match.
"""
import os
import re
import sys
import tempfile
import threading
import unittest

import numpy as np

import mcw

SAMPLE_DIR = None
JSON_MD = None


def json_fields(schema):
    """The field list of `schema` in docs/json.md."""
    with open(JSON_MD, encoding="utf-8") as f:
        text = f.read()
    section = text[text.index("### " + schema):]
    line = re.search(r"^Fields: (.*)$", section, re.M).group(1)
    return [f.strip("` ") for f in line.split(",")]


def object_fields(name):
    """The field list of the nested object *name* in docs/json.md."""
    with open(JSON_MD, encoding="utf-8") as f:
        text = f.read()
    line = re.search(r"^\*" + name + r"\* .*Fields: (.*)$", text, re.M).group(1)
    return [f.strip("` ") for f in line.split(",")]


class Fox:
    """The sample (290 vertices, 479 frames), read once through mcw.open."""
    frames = None
    faces = None

    @classmethod
    def load(cls):
        if cls.frames is None:
            with mcw.open(os.path.join(SAMPLE_DIR, "fox.pc2")) as r:
                cls.frames = r[:]
                cls.faces = r.faces
        return cls.frames, cls.faces


class RoundTrip(unittest.TestCase):
    def test_lossless_is_bit_exact(self):
        frames, faces = Fox.load()
        data = mcw.encode(frames, faces, lossless=True)
        self.assertIsInstance(data, bytes)
        r = mcw.open(data)
        self.assertEqual((r.frames, r.vertices, len(r)), (479, 290, 479))
        decoded = r[:]
        self.assertEqual(decoded.dtype, np.float32)
        self.assertEqual(decoded.shape, frames.shape)
        self.assertTrue(np.array_equal(decoded.view(np.uint32), frames.view(np.uint32)))
        self.assertTrue(np.array_equal(r.faces, faces))

    def test_kg_target_is_met(self):
        frames, faces = Fox.load()
        for kg in (0.5, 2.0):
            with self.subTest(kg=kg):
                r = mcw.open(mcw.encode(frames, faces, kg=kg))
                m = mcw.eval(frames, r)
                self.assertLessEqual(m["kg_percent"], kg)
                self.assertGreater(m["kg_percent"], 0)

    def test_float64_is_converted(self):
        frames, faces = Fox.load()
        a = mcw.encode(frames[:40], faces, lossless=True)
        b = mcw.encode(frames[:40].astype(np.float64), faces.astype(np.int32), lossless=True)
        self.assertEqual(a, b)

    def test_polygons_as_lists(self):
        # A quad and two triangles over 5 vertices, moving.
        t = np.linspace(0, 1, 12, dtype=np.float32)
        base = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0.5, 0]], np.float32)
        frames = np.stack([base + np.array([0, 0, 1], np.float32) * np.sin(3 * s) * base[:, :1] for s in t])
        polys = [[0, 1, 2, 3], [1, 4, 2], (3, 2, np.int64(4))]
        r = mcw.open(mcw.encode(frames, polys, lossless=True))
        self.assertEqual(r.faces, [[0, 1, 2, 3], [1, 4, 2], [3, 2, 4]])
        self.assertTrue(np.array_equal(r[:], frames))

    def test_targets_and_stats(self):
        frames, faces = Fox.load()
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "fox.mcw")
            stats = mcw.encode(frames, faces, max_error=0.01, gof=16, threads=1, path=path)
            self.assertEqual(list(stats), ["output"] + [f for f in json_fields("mcw.encode/1")
                                                        if f not in ("schema", "input", "output")])
            self.assertEqual(list(stats["parts"]), object_fields("parts"))
            self.assertEqual(stats["bytes"], os.path.getsize(path))
            self.assertEqual((stats["target"], stats["target_value"]), ("max-error", 0.01))
            self.assertEqual((stats["frames"], stats["vertices"], stats["gofs"]), (479, 290, 30))
            m = mcw.eval(frames, path)
            self.assertLessEqual(m["max_error"], 0.01)
            self.assertAlmostEqual(m["kg_percent"], stats["kg_percent"], places=6)
            info = mcw.open(path).info
            self.assertEqual((info["gof_size"], info["target"], info["bytes"]), (16, "max-error", stats["bytes"]))
            lossless = mcw.encode(frames, faces, lossless=True, path=path, overwrite=True)
            self.assertIsNone(lossless["target_value"])
            self.assertEqual(lossless["max_error"], 0)


    def test_kept_buffers_change_no_byte(self):
        frames, faces = Fox.load()
        before = mcw.encode(frames[:64], faces, kg=1)
        self.assertIsNone(mcw.keep_buffers_allocated())
        self.assertEqual(mcw.encode(frames[:64], faces, kg=1), before)


class RandomAccess(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        frames, faces = Fox.load()
        cls.data = mcw.encode(frames, faces, kg=1.0, gof=32)
        cls.full = mcw.open(cls.data)[:]

    def test_indices_and_slices_equal_a_full_read(self):
        r = mcw.open(self.data)
        full = self.full
        # Out of order, across GOF boundaries, from the end.
        for i in (478, 0, 31, 32, 250, 33, -1, -479, 100):
            got = r[i]
            self.assertEqual(got.shape, (290, 3))
            self.assertTrue(np.array_equal(got, full[i]), i)
        for s in (slice(10, 20), slice(30, 70), slice(-5, None), slice(None, None, 7), slice(470, 10, -3),
                  slice(5, 5), slice(400, 1000)):
            got = r[s]
            self.assertEqual(got.shape, full[s].shape, s)
            self.assertTrue(np.array_equal(got, full[s]), s)
        self.assertTrue(np.array_equal(r.read(100, 50), full[100:150]))
        self.assertTrue(np.array_equal(r[np.int64(7)], full[7]))
        self.assertEqual(sum(1 for _ in r), 479)

    def test_out_of_range(self):
        r = mcw.open(self.data)
        for i in (479, -480, 10**12, -10**30):
            with self.assertRaises(IndexError):
                r[i]
        with self.assertRaises(IndexError):
            r.read(470, 10)
        with self.assertRaises(IndexError):
            r.read(-1, 2)
        with self.assertRaises(TypeError):
            r["1"]

    def test_threads_share_a_reader(self):
        r = mcw.open(self.data)
        errors = []

        def work(k):
            for i in range(k, 479, 37):
                if not np.array_equal(r[i], self.full[i]):
                    errors.append(i)

        threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        self.assertEqual(errors, [])

    def test_close_and_context_manager(self):
        with mcw.open(self.data) as r:
            self.assertFalse(r.closed)
            r[0]
        self.assertTrue(r.closed)
        self.assertIn("closed", repr(r))
        with self.assertRaisesRegex(ValueError, "closed"):
            r[0]
        with self.assertRaisesRegex(ValueError, "closed"):
            mcw.eval(self.full, r)


class Metadata(unittest.TestCase):
    def test_metadata_round_trips(self):
        frames, faces = Fox.load()
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "fox.mcw")
            mcw.encode(frames[:20], faces, kg=1, metadata={"shot": "sq010_sh0200", "take": "3"}, path=path)
            r = mcw.open(path)
            self.assertEqual(r.metadata["shot"], "sq010_sh0200")
            self.assertEqual(r.metadata["take"], "3")
            self.assertEqual(r.metadata["encoder"], "mcw " + mcw.__version__)
            self.assertEqual(r.name, path)
            self.assertEqual(list(r.info), [f for f in json_fields("mcw.info/1")
                                            if f not in ("schema", "file", "metadata", "gof_list")])
            self.assertEqual(r.info["encoder"], "mcw " + mcw.__version__)
        source = mcw.open(os.path.join(SAMPLE_DIR, "fox.pc2"))
        self.assertEqual(source.metadata, {})
        self.assertIsNone(source.info)

    def test_reserved_key_is_refused(self):
        frames, faces = Fox.load()
        with self.assertRaisesRegex(mcw.Error, "encoder"):
            mcw.encode(frames[:8], faces, metadata={"encoder": "me"})
        with self.assertRaises(TypeError):
            mcw.encode(frames[:8], faces, metadata={"n": 1})


class Errors(unittest.TestCase):
    def test_error_is_a_value_error(self):
        self.assertTrue(issubclass(mcw.Error, ValueError))

    def test_bad_shapes(self):
        frames, faces = Fox.load()
        with self.assertRaisesRegex(ValueError, r"\(4, 290, 2\)"):
            mcw.encode(np.zeros((4, 290, 2), np.float32), faces)
        with self.assertRaisesRegex(ValueError, r"\(290, 3\)"):
            mcw.encode(frames[0], faces)
        with self.assertRaisesRegex(ValueError, r"\(10, 2\)"):
            mcw.encode(frames, np.zeros((10, 2), np.int32))
        with self.assertRaisesRegex(TypeError, "int32"):
            mcw.encode(frames.astype(np.int32), faces)
        with self.assertRaisesRegex(ValueError, "one of"):
            mcw.encode(frames, faces, kg=1, lossless=True)
        with self.assertRaisesRegex(ValueError, "positive"):
            mcw.encode(frames, faces, kg=-1)

    def test_library_errors_carry_its_message(self):
        frames, faces = Fox.load()
        bad = faces.copy()
        bad[3, 1] = 290
        with self.assertRaises(mcw.Error) as e:
            mcw.encode(frames, bad)
        self.assertIn("faces", str(e.exception))
        self.assertIn("290", str(e.exception))
        nan = frames[:10].copy()
        nan[4, 7, 1] = np.nan
        with self.assertRaises(mcw.Error) as e:
            mcw.encode(nan, faces)
        self.assertIn("<frames>: frame 4, vertex 7: NaN", str(e.exception))
        self.assertEqual(e.exception.code, "bad input")
        with self.assertRaisesRegex(mcw.Error, "infinite"):
            mcw.encode(np.full((4, 290, 3), 1e300), faces)
        with self.assertRaises(mcw.Error) as e:
            mcw.encode(frames, faces, gof=2)
        self.assertEqual(e.exception.code, "invalid argument")

    def test_missing_file(self):
        with tempfile.TemporaryDirectory() as tmp:
            for name in ("missing.mcw", "missing.pc2"):
                path = os.path.join(tmp, name)
                with self.assertRaises(mcw.Error) as e:
                    mcw.open(path)
                self.assertIn(path, str(e.exception))

    def test_corrupt_and_truncated_bytes(self):
        frames, faces = Fox.load()
        data = bytearray(mcw.encode(frames[:64], faces, kg=1, gof=16))
        with self.assertRaises(mcw.Error) as e:
            mcw.open(bytes(data[: len(data) // 2]))
        self.assertIn("<memory>", str(e.exception))
        with self.assertRaises(mcw.Error):
            mcw.open(b"not an mcw file at all")
        # A byte in the middle (a GOF's payload): the open may succeed, the read must not.
        data[len(data) // 2] ^= 0x5A
        with self.assertRaises(mcw.Error) as e:
            mcw.open(data)[:]
        self.assertIn("<memory>", str(e.exception))
        self.assertEqual(e.exception.code, "corrupt")

    def test_existing_path_is_not_overwritten(self):
        frames, faces = Fox.load()
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "x.mcw")
            with open(path, "wb") as f:
                f.write(b"keep")
            with self.assertRaises(mcw.Error) as e:
                mcw.encode(frames[:8], faces, path=path)
            self.assertIn(path, str(e.exception))
            with open(path, "rb") as f:
                self.assertEqual(f.read(), b"keep")
            mcw.encode(frames[:8], faces, path=path, overwrite=True)
            self.assertEqual(mcw.open(path).frames, 8)


class Eval(unittest.TestCase):
    def test_names_and_values(self):
        frames, faces = Fox.load()
        same = mcw.eval(frames, frames)
        self.assertEqual(list(same), [f for f in json_fields("mcw.eval/1")
                                      if f not in ("schema", "original", "decoded")])
        self.assertEqual((same["kg_percent"], same["max_error"], same["rmse"]), (0, 0, 0))
        self.assertIsNone(same["psnr_db"])
        moved = frames.copy()
        moved[:, 0, 0] += 0.25
        m = mcw.eval(frames, moved, faces=faces)
        self.assertAlmostEqual(m["max_error"], 0.25, places=5)
        self.assertGreater(m["kg_percent"], 0)
        self.assertGreater(m["sted_s"], 0)
        with self.assertRaises(mcw.Error):
            mcw.eval(frames, frames[:10])


def main():
    global SAMPLE_DIR, JSON_MD
    if len(sys.argv) != 3:
        sys.exit("usage: mcw_test.py SAMPLE_DIR JSON_MD")
    SAMPLE_DIR, JSON_MD = sys.argv[1], sys.argv[2]
    unittest.main(argv=[sys.argv[0], "-v"])


if __name__ == "__main__":
    main()
