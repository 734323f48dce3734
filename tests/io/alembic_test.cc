// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Alembic: the exporter files of ../shared/data/abc against the values they
// store themselves (sample counts, .selfBnds, the MurmurHash3 keys of every
// sample), the refusals (HDF5, changing topology), and the 44 malformed files
// of the reference library's regression tests (each a clean bad-input error).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>

#include "io/alembic.h"
#include "io/endian.h"
#include "io/io.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

namespace fs = std::filesystem;

std::string AbcDir() { return test::DataDir() + "/abc"; }

#define MCW_REQUIRE_ABC()                                                           \
  do {                                                                              \
    if (!std::filesystem::is_directory(AbcDir()))                                   \
      GTEST_SKIP() << "Alembic data folder " << AbcDir() << " is missing: skipped"; \
  } while (0)

bool IsBadInput(const Status& s) {
  return s.code() == StatusCode::kBadInput || s.code() == StatusCode::kTruncated;
}

const char* kGoodFiles[] = {"abctest_houdini.abc", "animatedcube_maya.abc", "cloth300_unity.abc",
                            "deformingsubd_houdini.abc", "mvpcloth_maya.abc"};

TEST(Murmur3, KnownValues) {
  // The empty input hashes to zero; one changed byte changes the digest.
  const std::array<uint8_t, 16> zero{};
  EXPECT_EQ(abc::Murmur3x64_128("", 0), zero);
  const std::string a(37, 'a');
  std::string b = a;
  b[36] = 'b';
  EXPECT_NE(abc::Murmur3x64_128(a.data(), a.size()), abc::Murmur3x64_128(b.data(), b.size()));
}

TEST(Alembic, NotOgawaIsRefused) {
  test::TempDir dir;
  test::WriteBytes(dir / "x.abc", std::string("not an alembic file at all"));
  auto r = OpenSequence(dir / "x.abc");
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(IsBadInput(r.status())) << r.status().ToString();
  EXPECT_NE(r.status().message().find("x.abc"), std::string::npos);
}

TEST(Alembic, Hdf5IsRefused) {
  MCW_REQUIRE_ABC();
  auto r = OpenSequence(AbcDir() + "/hdf5_cube_negative.abc");
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(IsBadInput(r.status()));
  EXPECT_NE(r.status().message().find("HDF5 Alembic, only Ogawa is supported"), std::string::npos)
      << r.status().message();
}

TEST(Alembic, ChangingTopologyIsRefusedNamingTheSample) {
  MCW_REQUIRE_ABC();
  const std::string path = AbcDir() + "/vartopo_velocity.abc";
  auto a = abc::Archive::Open(path);
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  std::vector<abc::MeshEntry> meshes;
  std::vector<std::string> skipped;
  abc::ListMeshes(*a, &meshes, &skipped);
  ASSERT_FALSE(meshes.empty());
  OpenOptions o;
  o.clip = meshes[0].object->full_name;  // OpenSequence: the clip names the mesh
  auto r = OpenSequence(path, o);
  Status s = r.ok() ? ReadAll(**r).status() : r.status();
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(IsBadInput(s));
  EXPECT_NE(s.message().find("changes at sample "), std::string::npos) << s.message();
}

// A crafted file whose compound properties each hold the one below twice,
// 40 levels deep (2^40 nodes if walked): refused at once by the node budget.
TEST(Alembic, SharedSubtreesAreBounded) {
  std::string f("Ogawa\xff\x00\x01", 8);
  f.append(8, '\0');  // root position, patched below
  auto u64 = [](std::string* s, uint64_t v) {
    for (int i = 0; i < 8; ++i) s->push_back(char(v >> (8 * i)));
  };
  auto data = [&](const std::string& bytes) {
    const uint64_t at = f.size();
    u64(&f, bytes.size());
    f += bytes;
    return at | 0x8000000000000000ull;
  };
  auto group = [&](const std::vector<uint64_t>& kids) {
    const uint64_t at = f.size();
    u64(&f, kids.size());
    for (uint64_t k : kids) u64(&f, k);
    return at;
  };
  // Two compound headers named "a": info 0 (compound, 8-bit sizes), size 1, "a".
  const std::string two_headers = std::string("\0\0\0\0\1a", 6) + std::string("\0\0\0\0\1a", 6);
  const uint64_t headers = data(two_headers);
  uint64_t level = 0;  // an empty compound
  for (int k = 0; k < 40; ++k) level = group({level, level, headers});
  const uint64_t top = group({level, data(std::string(32, '\0'))});
  const uint64_t v = data(std::string(4, '\0'));
  const uint64_t root =
      group({v, v, top, 0x8000000000000000ull, 0x8000000000000000ull, 0x8000000000000000ull});
  for (int i = 0; i < 8; ++i) f[8 + i] = char(root >> (8 * i));
  test::TempDir dir;
  test::WriteBytes(dir / "dag.abc", f);
  auto a = abc::Archive::Open(dir / "dag.abc");
  ASSERT_FALSE(a.ok());
  EXPECT_TRUE(IsBadInput(a.status()));
  EXPECT_NE(a.status().message().find("shared too often"), std::string::npos)
      << a.status().message();
}

// Every malformed file gives a bad-input error (exit 65) on open, on read and
// on describe, and none crashes or hangs (ctest's timeout would say).
TEST(Alembic, MalformedFilesGiveCleanErrors) {
  MCW_REQUIRE_ABC();
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(AbcDir() + "/malformed")) {
    const std::string path = e.path().string();
    ++files;
    auto d = DescribeAlembic(path);
    auto r = OpenSequence(path);
    Status s = r.ok() ? ReadAll(**r).status() : r.status();
    if (!r.ok() || !s.ok()) {
      EXPECT_TRUE(IsBadInput(s) || s.code() == StatusCode::kInvalidArgument) << s.ToString();
      EXPECT_NE(s.message().find(e.path().filename().string()), std::string::npos) << s.message();
    }
    EXPECT_TRUE(!r.ok() || !s.ok() || d.ok()) << path << ": read but not described";
    if (!d.ok()) {
      EXPECT_TRUE(IsBadInput(d.status())) << d.status().ToString();
    }
    EXPECT_FALSE(d.ok() && r.ok() && s.ok()) << path << ": a malformed file was read as valid";
  }
  EXPECT_EQ(files, 44);
}

// Bounding box of the stored (local) positions of one sample.
void Bounds(const float* p, uint32_t v, double lo[3], double hi[3]) {
  for (int k = 0; k < 3; ++k) lo[k] = INFINITY, hi[k] = -INFINITY;
  for (uint32_t i = 0; i < v; ++i)
    for (int k = 0; k < 3; ++k)
      lo[k] = std::min<double>(lo[k], p[3 * i + k]), hi[k] = std::max<double>(hi[k], p[3 * i + k]);
}

// The plan DescribeAlembic makes from its open archive (what `mcw info`
// lists and then opens) is PlanAlembic's, output for output, and so is its
// error where nothing would be written.
TEST(Alembic, DescribedPlanIsPlanAlembics) {
  MCW_REQUIRE_ABC();
  std::vector<std::string> paths;
  for (const char* name : kGoodFiles) paths.push_back(AbcDir() + "/" + name);
  paths.push_back(AbcDir() + "/vartopo_velocity.abc");
  for (const std::string& path : paths) {
    SCOPED_TRACE(path);
    StatusOr<AlembicPlan> described = InternalError("not planned");
    auto text = DescribeAlembic(path, &described);
    ASSERT_TRUE(text.ok()) << text.status().ToString();
    auto planned = PlanAlembic(path, false);
    ASSERT_EQ(described.ok(), planned.ok()) << described.status().ToString();
    if (!planned.ok()) {
      EXPECT_EQ(described.status().message(), planned.status().message());
      continue;
    }
    ASSERT_EQ(described->outputs.size(), planned->outputs.size());
    for (size_t i = 0; i < planned->outputs.size(); ++i) {
      EXPECT_EQ(described->outputs[i].object, planned->outputs[i].object);
      EXPECT_EQ(described->outputs[i].name, planned->outputs[i].name);
      EXPECT_EQ(described->outputs[i].mesh, planned->outputs[i].mesh);
    }
    ASSERT_EQ(described->meshes.size(), planned->meshes.size());
    for (size_t i = 0; i < planned->meshes.size(); ++i) {
      EXPECT_EQ(described->meshes[i].object, planned->meshes[i].object);
      EXPECT_EQ(described->meshes[i].frames, planned->meshes[i].frames);
      EXPECT_EQ(described->meshes[i].skip, planned->meshes[i].skip);
    }
    EXPECT_EQ(described->notes, planned->notes);
  }
}

// Every mesh of every exporter file: P's keys are the hashes of its samples,
// each sample's bounding box is .selfBnds, counts agree with the file; a
// static mesh (the cloth files' sphere and collider) is one frame, which
// every one of its samples repeats.
TEST(Alembic, ExporterFilesAgreeWithWhatTheyStore) {
  MCW_REQUIRE_ABC();
  for (const char* name : kGoodFiles) {
    const std::string path = AbcDir() + "/" + name;
    SCOPED_TRACE(path);
    auto a = abc::Archive::Open(path);
    ASSERT_TRUE(a.ok()) << a.status().ToString();
    std::vector<abc::MeshEntry> meshes;
    std::vector<std::string> skipped;
    abc::ListMeshes(*a, &meshes, &skipped);
    ASSERT_FALSE(meshes.empty());
    for (const abc::MeshEntry& m : meshes) {
      SCOPED_TRACE(m.object->full_name);
      const abc::Property* p = m.geom->Find("P");
      const abc::Property* bnds = m.geom->Find(".selfBnds");
      ASSERT_NE(p, nullptr);
      auto r = OpenAlembic(path, {}, AlembicOptions{m.object->full_name, true});
      ASSERT_TRUE(r.ok()) << r.status().ToString();
      const uint32_t frames = m.deforming ? p->num_samples : 1;
      ASSERT_EQ((*r)->frame_count(), frames);
      auto all = ReadAll(**r);
      ASSERT_TRUE(all.ok()) << all.status().ToString();
      auto counts = a->ReadSample(*m.geom->Find(".faceCounts"), 0);
      ASSERT_TRUE(counts.ok());
      EXPECT_EQ(all->mesh.face_count(), counts->bytes.size() / 4);
      for (uint32_t f = 0; f < p->num_samples; ++f) {
        const float* frame = all->frame(std::min(f, frames - 1));
        auto s = a->ReadSample(*p, f);
        ASSERT_TRUE(s.ok()) << s.status().ToString();
        ASSERT_EQ(s->bytes.size(), size_t(all->vertex_count) * 12);
        EXPECT_EQ(s->key, abc::Murmur3x64_128(s->bytes.data(), s->bytes.size())) << "sample " << f;
        EXPECT_EQ(std::memcmp(s->bytes.data(), frame, s->bytes.size()), 0) << "sample " << f;
        if (!bnds) continue;
        auto b = a->ReadSample(*bnds, std::min(f, bnds->num_samples - 1));
        ASSERT_TRUE(b.ok());
        ASSERT_EQ(b->bytes.size(), 48u);
        EXPECT_EQ(b->key, abc::Murmur3x64_128(b->bytes.data(), b->bytes.size()));
        double lo[3], hi[3];
        Bounds(frame, all->vertex_count, lo, hi);
        for (int k = 0; k < 3; ++k) {
          EXPECT_EQ(lo[k], std::bit_cast<double>(abc::LoadLE64(b->bytes.data() + 8 * k)))
              << "sample " << f;
          EXPECT_EQ(hi[k], std::bit_cast<double>(abc::LoadLE64(b->bytes.data() + 24 + 8 * k)))
              << "sample " << f;
        }
      }
    }
  }
}

// Compares two trees node by node: headers, every stored sample's key,
// bytes and dimensions.
void ExpectSameProperty(const abc::Archive& a, const abc::Property& p, const abc::Archive& b,
                        const abc::Property& q, const std::string& where) {
  SCOPED_TRACE(where);
  ASSERT_EQ(p.name, q.name);
  EXPECT_EQ(p.metadata, q.metadata);
  ASSERT_EQ(p.type, q.type);
  if (p.type == abc::Property::Type::kCompound) {
    ASSERT_EQ(p.children.size(), q.children.size());
    for (size_t i = 0; i < p.children.size(); ++i)
      ExpectSameProperty(a, p.children[i], b, q.children[i], where + "/" + p.children[i].name);
    return;
  }
  EXPECT_EQ(p.pod, q.pod);
  EXPECT_EQ(p.extent, q.extent);
  EXPECT_EQ(p.homogenous, q.homogenous);
  ASSERT_EQ(p.num_samples, q.num_samples);
  EXPECT_EQ(p.StoredSamples(), q.StoredSamples());
  EXPECT_EQ(p.time_sampling, q.time_sampling);
  for (uint32_t i = 0; i < p.num_samples; ++i) {
    auto x = a.ReadSample(p, i), y = b.ReadSample(q, i);
    ASSERT_TRUE(x.ok() && y.ok());
    EXPECT_EQ(x->stored_index, y->stored_index);
    EXPECT_EQ(x->key, y->key) << "sample " << i;
    EXPECT_EQ(x->bytes, y->bytes) << "sample " << i;
    EXPECT_EQ(x->dims, y->dims) << "sample " << i;
  }
}

void ExpectSameObject(const abc::Archive& a, const abc::Object& o, const abc::Archive& b,
                      const abc::Object& p) {
  SCOPED_TRACE(o.full_name);
  ASSERT_EQ(o.full_name, p.full_name);
  EXPECT_EQ(o.metadata, p.metadata);
  ExpectSameProperty(a, o.properties, b, p.properties, o.full_name);
  ASSERT_EQ(o.children.size(), p.children.size());
  for (size_t i = 0; i < o.children.size(); ++i)
    ExpectSameObject(a, o.children[i], b, p.children[i]);
}

// Every stored sample of a tree in file order, labelled by the first stored
// sample whose data block it shares: the pattern of what was stored once.
void SharingLabels(const abc::Archive& a, const abc::Property& p, std::map<uint64_t, size_t>* first,
                   std::vector<size_t>* labels) {
  if (p.type == abc::Property::Type::kCompound) {
    for (const abc::Property& c : p.children) SharingLabels(a, c, first, labels);
    return;
  }
  for (uint32_t j = 0; j < p.StoredSamples(); ++j) {
    auto s = a.ReadSample(p, j == 0 ? 0 : p.first_changed + j - 1);
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    const size_t next = first->size();
    labels->push_back(first->emplace(s->entry, next).first->second);
  }
}
std::vector<size_t> SharingLabels(const abc::Archive& a) {
  std::map<uint64_t, size_t> first;
  std::vector<size_t> labels;
  std::vector<const abc::Object*> todo = {&a.top()};
  while (!todo.empty()) {
    const abc::Object* o = todo.back();
    todo.pop_back();
    SharingLabels(a, o->properties, &first, &labels);
    for (const abc::Object& c : o->children) todo.push_back(&c);
  }
  return labels;
}

// Every shared .abc (the topology-changing one included) written back from
// its tree reads back the same, node by node and sample by sample, with the
// same samples stored once (shared data blocks) as in the original.
TEST(AlembicWriter, ReEmitsEveryExporterFile) {
  MCW_REQUIRE_ABC();
  test::TempDir dir;
  std::vector<std::string> files(std::begin(kGoodFiles), std::end(kGoodFiles));
  files.push_back("vartopo_velocity.abc");
  for (const std::string& name : files) {
    SCOPED_TRACE(name);
    auto a = abc::Archive::Open(AbcDir() + "/" + name);
    ASSERT_TRUE(a.ok()) << a.status().ToString();
    auto tree = abc::CopyTree(*a);
    ASSERT_TRUE(tree.ok()) << tree.status().ToString();
    const std::string out = dir / name;
    ASSERT_TRUE(abc::WriteArchive(out, false, a->metadata(), a->time_samplings(), *tree).ok());
    auto b = abc::Archive::Open(out);
    ASSERT_TRUE(b.ok()) << b.status().ToString();
    EXPECT_EQ(a->metadata(), b->metadata());
    ASSERT_EQ(a->time_samplings().size(), b->time_samplings().size());
    for (size_t i = 0; i < a->time_samplings().size(); ++i) {
      EXPECT_EQ(a->time_samplings()[i].times, b->time_samplings()[i].times);
      EXPECT_EQ(a->time_samplings()[i].time_per_cycle, b->time_samplings()[i].time_per_cycle);
      EXPECT_EQ(a->time_samplings()[i].max_samples, b->time_samplings()[i].max_samples);
    }
    ExpectSameObject(*a, a->top(), *b, b->top());
    const std::vector<size_t> before = SharingLabels(*a), after = SharingLabels(*b);
    EXPECT_EQ(before, after);
    std::printf("re-emit %s: %zu stored samples in %zu blocks; %llu bytes, re-emitted %llu\n",
                name.c_str(), before.size(), std::set<size_t>(before.begin(), before.end()).size(),
                static_cast<unsigned long long>(fs::file_size(AbcDir() + "/" + name)),
                static_cast<unsigned long long>(fs::file_size(out)));
  }
}

// A sequence with repeated frames is written as Alembic's writer writes it:
// the frames before the first change and after the last one are not
// stored, a repeat in between points at the block already written (as does
// any payload seen before), and every frame reads back exact.
TEST(AlembicWriter, RepeatedFramesAreStoredOnce) {
  test::TempDir dir;
  Sequence s = test::MakeWaveSequence(40, 9);
  const size_t n = size_t(s.vertex_count) * 3;
  auto copy = [&](uint32_t from, uint32_t to) { std::copy_n(s.frame(from), n, s.frame(to)); };
  copy(0, 1);  // frames: 0 0 2 2 4 0 6 6 6
  copy(2, 3);
  copy(0, 5);
  copy(6, 7);
  copy(6, 8);
  auto r = MakeMemoryReader(s);
  ASSERT_TRUE(WriteSequence(*r, dir / "rep.abc").ok());
  auto a = abc::Archive::Open(dir / "rep.abc");
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  const abc::Property* p = a->top().children[0].properties.Find(".geom")->Find("P");
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->num_samples, 9u);
  EXPECT_EQ(p->first_changed, 2u);
  EXPECT_EQ(p->last_changed, 6u);
  EXPECT_EQ(p->StoredSamples(), 6u);  // 0, 2, 3, 4, 5, 6
  std::vector<uint64_t> entry(9);
  for (uint32_t f = 0; f < 9; ++f) {
    auto x = a->ReadSample(*p, f);
    ASSERT_TRUE(x.ok());
    entry[f] = x->entry;
    EXPECT_EQ(x->key, abc::Murmur3x64_128(x->bytes.data(), x->bytes.size()));
    EXPECT_EQ(std::memcmp(x->bytes.data(), s.frame(f), n * 4), 0) << "frame " << f;
  }
  EXPECT_EQ(entry[3], entry[2]);
  EXPECT_EQ(entry[5], entry[0]);
  EXPECT_EQ(entry[8], entry[6]);
  EXPECT_NE(entry[4], entry[2]);
  // Four distinct frames: four P blocks of V * 12 bytes, however many uses.
  const size_t faces = (s.mesh.face_vertices.size() + s.mesh.face_count()) * 4;
  EXPECT_LT(fs::file_size(dir / "rep.abc"), 5 * n * 4 + faces + 4096);
  auto back = OpenSequence(dir / "rep.abc");
  ASSERT_TRUE(back.ok());
  auto all = ReadAll(**back);
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(std::memcmp(all->positions.data(), s.positions.data(), s.positions.size() * 4), 0);
}

// A sequence written as .abc reads back with the same faces and every
// position bit for bit, and its stored bounds and keys agree with it.
TEST(AlembicWriter, SequenceRoundTripIsExact) {
  test::TempDir dir;
  Sequence s = test::MakeWaveSequence(7, 5);
  s.info.frame_rate = 25;
  auto r = MakeMemoryReader(s);
  ASSERT_TRUE(WriteSequence(*r, dir / "wave.abc").ok());
  auto back = OpenSequence(dir / "wave.abc");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  auto all = ReadAll(**back);
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->mesh, s.mesh);
  EXPECT_EQ(all->frame_count, s.frame_count);
  EXPECT_EQ(all->info.frame_rate, 25);
  ASSERT_EQ(all->positions.size(), s.positions.size());
  EXPECT_EQ(std::memcmp(all->positions.data(), s.positions.data(), s.positions.size() * 4), 0);
  auto a = abc::Archive::Open(dir / "wave.abc");
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(abc::MetaGet(a->metadata(), "_ai_Application"), "mcw");
  ASSERT_EQ(a->top().children.size(), 1u);
  EXPECT_EQ(a->top().children[0].full_name, "/wave");
  const abc::Property* geom = a->top().children[0].properties.Find(".geom");
  ASSERT_NE(geom, nullptr);
  const abc::Property* p = geom->Find("P");
  ASSERT_NE(p, nullptr);
  for (uint32_t f = 0; f < s.frame_count; ++f) {
    auto x = a->ReadSample(*p, f);
    ASSERT_TRUE(x.ok());
    EXPECT_EQ(x->key, abc::Murmur3x64_128(x->bytes.data(), x->bytes.size()));
  }
  // An existing output is not replaced unless asked.
  EXPECT_FALSE(WriteSequence(*r, dir / "wave.abc").ok());
}

// UVs and normals per corner go out as indexed face-varying parameters and
// come back the same (the winding reversal undone).
TEST(AlembicWriter, AttributesRoundTrip) {
  test::TempDir dir;
  Sequence s = test::MakeWaveSequence(4, 3);
  const size_t corners = s.mesh.face_vertices.size();
  for (size_t c = 0; c < corners; ++c) {
    s.attributes.uv_corners.push_back(uint32_t(c % 5));
    s.attributes.normal_corners.push_back(uint32_t(c % 2));
  }
  for (int i = 0; i < 10; ++i) s.attributes.uvs.push_back(0.1f * float(i));
  s.attributes.normals = {0, 0, 1, 0, 1, 0};
  auto r = MakeMemoryReader(s);
  ASSERT_TRUE(WriteSequence(*r, dir / "wave.abc").ok());
  auto back = OpenSequence(dir / "wave.abc");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ((*back)->attributes(), s.attributes);
}

// The exporters' UVs (indexed, face-varying) and normals (indexed, plain) are read.
TEST(Alembic, ExporterAttributesAreRead) {
  MCW_REQUIRE_ABC();
  struct Case {
    const char* file;
    const char* object;
    bool uvs, normals;
  };
  for (const Case& c :
       {Case{"abctest_houdini.abc", "/sphere1/OUT", true, true},
        Case{"cloth300_unity.abc", "/Sphere (000033D0)/Sphere", true, true},
        Case{"mvpcloth_maya.abc", "/pCube1/pCubeShape1", true, true}}) {  // N plain there
    SCOPED_TRACE(c.file);
    auto r = OpenAlembic(AbcDir() + "/" + c.file, {}, AlembicOptions{c.object, false});
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    const MeshAttributes& a = (*r)->attributes();
    const size_t corners = (*r)->mesh().face_vertices.size();
    EXPECT_EQ(!a.uvs.empty(), c.uvs);
    EXPECT_EQ(!a.normals.empty(), c.normals);
    if (c.uvs) {
      ASSERT_EQ(a.uv_corners.size(), corners);
      for (uint32_t i : a.uv_corners) EXPECT_LT(size_t(i) * 2, a.uvs.size());
    }
    if (c.normals) {
      ASSERT_EQ(a.normal_corners.size(), corners);
      for (uint32_t i : a.normal_corners) EXPECT_LT(size_t(i) * 3, a.normals.size());
    }
  }
}

// Dev sequences: PC2 -> .abc -> PC2 gives the same bytes.
TEST(AlembicWriter, DevSequencesRoundTripThroughAbc) {
  MCW_REQUIRE_DATA();
  test::TempDir dir;
  for (const char* name : {"cow", "horse-gallop"}) {
    SCOPED_TRACE(name);
    auto in = OpenSequence(test::DataPath(std::string(name) + ".pc2"));
    ASSERT_TRUE(in.ok()) << in.status().ToString();
    ASSERT_TRUE(WriteSequence(**in, dir / (std::string(name) + ".abc")).ok());
    auto abc = OpenSequence(dir / (std::string(name) + ".abc"));
    ASSERT_TRUE(abc.ok()) << abc.status().ToString();
    EXPECT_EQ((*abc)->mesh(), (*in)->mesh());
    WriteOptions w;
    w.write_mesh = false;
    ASSERT_TRUE(WriteSequence(**abc, dir / (std::string(name) + ".pc2"), w).ok());
    const std::string original = test::ReadBytes(test::DataPath(std::string(name) + ".pc2"));
    const std::string again = test::ReadBytes(dir / (std::string(name) + ".pc2"));
    // The header's start frame and rate are PC2's own; the frames must match.
    ASSERT_EQ(original.size(), again.size());
    EXPECT_EQ(original.compare(32, std::string::npos, again, 32, std::string::npos), 0);
  }
}

}  // namespace
}  // namespace mcw
