/*
 * vdb_scan.cpp — the bounds-checked walk of a .vdb file before OpenVDB reads it (see
 * vdb_scan.h for what it checks and why).
 *
 * The walk mirrors OpenVDB 10's reader (io/Archive.cc, io/GridDescriptor.cc,
 * MetaMap::readMeta, math/Maps.h, tree/RootNode.h, InternalNode.h, LeafNode*.h,
 * io/Compression.h readCompressedValues / readData, io/Compression.cc bloscFromStream /
 * unzipFromStream), byte for byte, on a FILE* whose reads cannot pass `end` (the file's
 * size, or the end of the span being walked). Where OpenVDB reads a fixed amount whatever
 * the file states (a typed metadata value reads sizeof(T) and ignores the stated size), the
 * walk requires the stated size to be that amount, so the two never drift apart.
 *
 * Layout walked (little-endian, format 222-224): magic int64, version uint32, library
 * major/minor uint32, has-offsets byte, UUID 36 bytes, file metadata, grid count int32,
 * then per grid a descriptor (unique name, type, instance parent: uint32 length + bytes;
 * grid / block / end offsets int64) followed by the grid: compression flags uint32,
 * metadata, transform, [topology up to the block offset, buffers up to the end offset].
 * Topology: buffer count int32 (1), root background, tile and child counts, tiles (coord,
 * value, active byte), children (coord, then the 32^3 internal node: child and value
 * masks, compressed values, its 16^3 children likewise, their 8^3 leaves' value masks).
 * Buffers: per leaf in the same order, its value mask and compressed values (bool leaves:
 * masks and origin; mask leaves: mask and origin). Compressed values: a metadata byte
 * (0-6), zero to two inactive values, a selection mask, then the active (mask-compressed)
 * or all values as one chunk: blosc or zip with an int64 size prefix (negative: that many
 * uncompressed bytes follow), or raw.
 *
 * Invariants: every read is bounded by `end`; counts are bounded by the bytes left before
 * anything is sized by them; memory used is at most a few times the file's topology bytes.
 */
#include "voxelize/vdb_scan.h"

#include <openvdb/Metadata.h>
#include <openvdb/io/Compression.h>
#include <openvdb/io/DelayedLoadMetadata.h>
#include <openvdb/math/Maps.h>
#include <openvdb/points/StreamCompression.h>

#include <array>
#include <cinttypes>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

/* What a grid's tree holds: bytes per value in memory (root background, tiles, inactive
 * values), bytes per value stored as half (0: not a real type, never halved), leaf kind. */
enum leaf_kind { LEAF_VALUES, LEAF_BOOL, LEAF_MASK };

struct tree_kind {
    const char *type;
    uint32_t value_bytes;
    uint32_t half_bytes;
    leaf_kind leaf;
};

const tree_kind tree_kinds[] = {
    {"Tree_float_5_4_3", 4, 2, LEAF_VALUES}, {"Tree_double_5_4_3", 8, 2, LEAF_VALUES},
    {"Tree_int32_5_4_3", 4, 0, LEAF_VALUES}, {"Tree_int64_5_4_3", 8, 0, LEAF_VALUES},
    {"Tree_vec3i_5_4_3", 12, 0, LEAF_VALUES}, {"Tree_vec3s_5_4_3", 12, 6, LEAF_VALUES},
    {"Tree_vec3d_5_4_3", 24, 6, LEAF_VALUES}, {"Tree_bool_5_4_3", 1, 0, LEAF_BOOL},
    {"Tree_mask_5_4_3", 1, 0, LEAF_MASK},
};

const char half_suffix[] = "_HalfFloat"; /* GridDescriptor's mark of half-float storage */
const uint32_t blosc_header_bytes = 16;  /* c-blosc 1.x: version, flags, typesize, nbytes, blocksize, cbytes */
const uint32_t leaf_mask_words = 8;      /* 8^3 bits */

/* Thrown inside the walk with the reason; caught at the entry point. */
struct refusal {
    std::string what;
};

using leaf_mask = std::array<uint64_t, leaf_mask_words>;

class walker {
  public:
    walker(std::FILE *f, uint64_t size) : f_(f), size_(size), end_(size) {}

    [[noreturn]] void fail(const char *fmt, ...) const
    {
        char buf[512];
        va_list ap;
        va_start(ap, fmt);
        std::vsnprintf(buf, sizeof buf, fmt, ap);
        va_end(ap);
        char where[64];
        std::snprintf(where, sizeof where, " (byte %" PRIu64 ")", pos_);
        throw refusal{context_ + buf + where};
    }

    uint64_t left() const { return end_ - pos_; }

    void bytes(void *dst, uint64_t n, const char *what)
    {
        if (n > left())
            fail("truncated or corrupt: %s needs %" PRIu64 " bytes, %" PRIu64 " are left", what, n, left());
        if (std::fread(dst, 1, size_t(n), f_) != size_t(n))
            fail("read error in %s", what);
        pos_ += n;
    }

    void skip(uint64_t n, const char *what)
    {
        if (n > left())
            fail("truncated or corrupt: %s needs %" PRIu64 " bytes, %" PRIu64 " are left", what, n, left());
        pos_ += n;
        if (fseeko(f_, off_t(pos_), SEEK_SET) != 0)
            fail("seek error in %s", what);
    }

    template <typename T> T value(const char *what)
    {
        T v;
        bytes(&v, sizeof v, what);
        return v;
    }

    /* OpenVDB's string: a uint32 length and that many bytes. */
    std::string string(const char *what)
    {
        const uint32_t n = value<uint32_t>(what);
        if (n > left())
            fail("%s states %" PRIu32 " bytes, %" PRIu64 " are left", what, n, left());
        std::string s(n, '\0');
        if (n > 0)
            bytes(&s[0], n, what);
        return s;
    }

    void seek_span(uint64_t from, uint64_t to)
    {
        pos_ = from;
        end_ = to;
        if (fseeko(f_, off_t(pos_), SEEK_SET) != 0)
            fail("seek error");
    }

    void walk_file();

  private:
    void walk_meta_map(const char *label);
    void walk_delayed_load(uint32_t stated);
    void walk_transform(int depth);
    void walk_grid(const tree_kind &kind, bool half, bool instance, const uint64_t *span);
    void walk_root(const tree_kind &kind, bool half, uint32_t compression);
    void walk_internal(int log2dim, const tree_kind &kind, bool half, uint32_t compression);
    void walk_compressed_values(uint64_t count, const uint64_t *mask, uint32_t words, const tree_kind &kind,
                                bool half, uint32_t compression);
    void walk_chunk(uint64_t expected, uint32_t compression);
    void walk_blosc_header(uint64_t stated, uint64_t expected, bool padded);
    void walk_buffers(const tree_kind &kind, bool half, uint32_t compression);

    std::FILE *f_;
    uint64_t size_, pos_ = 0, end_;
    std::string context_;           /* "grid 'name': " while a grid is walked */
    std::vector<leaf_mask> leaves_; /* topology's leaf value masks, in buffer order */
};

uint64_t count_on(const uint64_t *mask, uint32_t words)
{
    uint64_t n = 0;
    for (uint32_t i = 0; i < words; ++i)
        n += uint64_t(__builtin_popcountll(mask[i]));
    return n;
}

/* The bytes a map of this registered type reads: what a default one writes (both sides
 * of each map are the same fixed list of vectors or a matrix). */
uint64_t map_bytes(const std::string &type)
{
    std::ostringstream os;
    openvdb::math::MapRegistry::createMap(type)->write(os);
    return uint64_t(os.str().size());
}

void walker::walk_file()
{
    if (value<int64_t>("magic") != int64_t(openvdb::OPENVDB_MAGIC))
        fail("not an OpenVDB file (bad magic)");
    const uint32_t version = value<uint32_t>("header");
    if (version < openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION || version > openvdb::OPENVDB_FILE_VERSION)
        fail("OpenVDB file format %" PRIu32 "; skinvdb reads formats %d-%d (OpenVDB 2.0 on)", version,
             int(openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION), int(openvdb::OPENVDB_FILE_VERSION));
    skip(8, "header (library version)");
    const bool offsets = value<char>("header") != 0; /* 0: a stream, each grid follows its descriptor */
    skip(36, "header (UUID)");
    walk_meta_map("file metadata");
    const int32_t grids = value<int32_t>("grid count");
    if (grids < 0 || uint64_t(grids) > left() / 36)
        fail("corrupt grid count %" PRId32, grids);
    for (int32_t i = 0; i < grids; ++i) {
        context_.clear();
        const std::string name = string("grid name");
        std::string type = string("grid type");
        const bool instance = !string("grid instance parent").empty();
        const int64_t grid_pos = value<int64_t>("grid offsets"), block_pos = value<int64_t>("grid offsets"),
                      end_pos = value<int64_t>("grid offsets");
        context_ = "grid '" + name.substr(0, name.find('\x1e')) + "': ";
        const bool half = type.size() > std::strlen(half_suffix) &&
                          type.compare(type.size() - std::strlen(half_suffix), std::string::npos, half_suffix) == 0;
        if (half)
            type.resize(type.size() - std::strlen(half_suffix));
        const tree_kind *kind = nullptr;
        for (const tree_kind &k : tree_kinds)
            if (type == k.type)
                kind = &k;
        if (!kind)
            fail("grid type '%.64s' is not one skinvdb reads (float, double, int32, int64, vec3i, vec3s, vec3d, bool "
                 "or mask trees of 5-4-3 nodes)",
                 type.c_str());
        if (!offsets) {
            walk_grid(*kind, half, instance, nullptr);
            continue;
        }
        if (!(int64_t(pos_) <= grid_pos && grid_pos <= end_pos && uint64_t(end_pos) <= size_ &&
              (instance || (grid_pos <= block_pos && block_pos <= end_pos))))
            fail("truncated or corrupt: its offsets (grid %" PRId64 ", buffers %" PRId64 ", end %" PRId64
                 ") do not fit in order in the file's %" PRIu64 " bytes",
                 grid_pos, block_pos, end_pos, size_);
        seek_span(uint64_t(grid_pos), uint64_t(end_pos));
        const uint64_t span[2] = {uint64_t(block_pos), uint64_t(end_pos)};
        walk_grid(*kind, half, instance, span);
        seek_span(uint64_t(end_pos), size_); /* the next descriptor starts at this grid's end */
    }
}

/* MetaMap::readMeta: a uint32 count, then per entry name, type name, uint32 size, value. */
void walker::walk_meta_map(const char *label)
{
    const uint32_t count = value<uint32_t>(label);
    if (count > left() / 12)
        fail("%s: corrupt entry count %" PRIu32, label, count);
    for (uint32_t i = 0; i < count; ++i) {
        const std::string name = string(label);
        const std::string type = string(label);
        const uint32_t stated = value<uint32_t>(label);
        if (stated > left())
            fail("%s '%.64s' states %" PRIu32 " bytes, %" PRIu64 " are left", label, name.c_str(), stated, left());
        if (!openvdb::Metadata::isRegisteredType(type) || type == openvdb::StringMetadata::staticTypeName()) {
            skip(stated, label); /* read as stated: unknown types and strings */
        } else if (type == openvdb::io::DelayedLoadMetadata::staticTypeName()) {
            walk_delayed_load(stated);
        } else {
            const uint32_t fixed = openvdb::Metadata::createMetadata(type)->size();
            if (stated != fixed)
                fail("%s '%.64s' of type %.32s states %" PRIu32 " bytes; that type holds %" PRIu32, label,
                     name.c_str(), type.c_str(), stated, fixed);
            skip(stated, label);
        }
    }
}

/* DelayedLoadMetadata::readValue: leaf count, a mask byte per leaf and (unless the size is
 * 0xffffffff) an int64 per leaf, each block blosc-compressed (its size > 0) or raw. It
 * sizes both arrays by the count and reads past the stated size if its blocks run over. */
void walker::walk_delayed_load(uint32_t stated)
{
    if (stated == 0)
        return;
    const uint64_t start = pos_;
    const uint32_t count = value<uint32_t>("delayed-load metadata");
    if (count > left())
        fail("delayed-load metadata: corrupt leaf count %" PRIu32, count);
    const uint32_t mask_bytes = value<uint32_t>("delayed-load metadata");
    if (mask_bytes > 0)
        walk_blosc_header(mask_bytes, count, true);
    else
        skip(count, "delayed-load metadata");
    const uint32_t size_bytes = value<uint32_t>("delayed-load metadata");
    if (size_bytes != UINT32_MAX) {
        if (size_bytes > 0)
            walk_blosc_header(size_bytes, uint64_t(count) * 8, true);
        else
            skip(uint64_t(count) * 8, "delayed-load metadata");
    }
    if (pos_ - start > stated)
        fail("delayed-load metadata holds %" PRIu64 " bytes, states %" PRIu32, pos_ - start, stated);
    skip(stated - (pos_ - start), "delayed-load metadata");
}

/* Transform::read: the map's type name, then the map (a frustum holds a second map). */
void walker::walk_transform(int depth)
{
    const std::string type = string("transform");
    if (!openvdb::math::MapRegistry::isRegistered(type))
        fail("transform of unknown type '%.64s'", type.c_str());
    if (type == openvdb::math::NonlinearFrustumMap::mapType()) {
        if (depth > 0)
            fail("a frustum transform inside a frustum transform");
        skip(6 * 8 + 2 * 8, "frustum transform"); /* bounding box, taper, depth */
        walk_transform(depth + 1);
    } else {
        skip(map_bytes(type), "transform");
    }
}

/* One grid from its compression flags on; `span`: its buffer and end offsets (NULL in a
 * stream, where nothing bounds it but the file). */
void walker::walk_grid(const tree_kind &kind, bool half, bool instance, const uint64_t *span)
{
    const uint32_t compression = value<uint32_t>("compression flags");
    if (compression & ~uint32_t(openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK |
                                openvdb::io::COMPRESS_BLOSC))
        fail("unknown compression flags 0x%" PRIx32, compression);
    walk_meta_map("grid metadata");
    walk_transform(0);
    if (instance) { /* shares its parent's tree: nothing more */
        if (span && pos_ != span[1])
            fail("instance grid ends at byte %" PRIu64 ", its end offset says %" PRIu64, pos_, span[1]);
        return;
    }
    if (span)
        end_ = span[0]; /* the topology stays before the buffers */
    if (value<int32_t>("topology") != 1)
        fail("corrupt topology: its buffer count is not 1");
    leaves_.clear();
    walk_root(kind, half, compression);
    if (!span) {
        walk_buffers(kind, half, compression);
        return;
    }
    if (pos_ != span[0])
        fail("its topology ends at byte %" PRIu64 ", its buffer offset says %" PRIu64, pos_, span[0]);
    end_ = span[1];
    walk_buffers(kind, half, compression);
    if (pos_ != span[1])
        fail("its buffers end at byte %" PRIu64 ", its end offset says %" PRIu64, pos_, span[1]);
}

/* RootNode::readTopology: tiles and 32^3 children, keyed by their origins in one ordered
 * table; OpenVDB reads the children's buffers in key order, so the file's children must be
 * in that order (and every key unique, every origin on the 4096-voxel lattice). */
void walker::walk_root(const tree_kind &kind, bool half, uint32_t compression)
{
    skip(kind.value_bytes, "root background");
    const uint32_t tiles = value<uint32_t>("root"), children = value<uint32_t>("root");
    if (tiles > left() / (12 + kind.value_bytes + 1))
        fail("corrupt root: %" PRIu32 " tiles", tiles);
    if (children > left() / (12 + 2 * 4096 + 1))
        fail("corrupt root: %" PRIu32 " children", children);
    using key = std::array<int32_t, 3>; /* compared as Coord: x, then y, then z */
    std::set<key> keys;
    key previous{};
    for (uint32_t i = 0; i < tiles + children; ++i) {
        key k;
        bytes(k.data(), sizeof k, "root");
        if ((k[0] | k[1] | k[2]) & 4095)
            fail("corrupt root: a %s at (%" PRId32 ", %" PRId32 ", %" PRId32 ") off the 4096-voxel lattice",
                 i < tiles ? "tile" : "child", k[0], k[1], k[2]);
        if (i > tiles && !(previous < k))
            fail("corrupt root: its children are not in order of their origins");
        previous = k;
        if (!keys.insert(k).second)
            fail("corrupt root: two entries at (%" PRId32 ", %" PRId32 ", %" PRId32 ")", k[0], k[1], k[2]);
        if (i < tiles)
            skip(kind.value_bytes + 1, "root tile");
        else
            walk_internal(5, kind, half, compression);
    }
}

/* InternalNode::readTopology: child mask, value mask, all values compressed, children. */
void walker::walk_internal(int log2dim, const tree_kind &kind, bool half, uint32_t compression)
{
    const uint32_t words = (1u << (3 * log2dim)) / 64;
    std::vector<uint64_t> child(words), values(words);
    bytes(child.data(), words * 8, "internal node child mask");
    bytes(values.data(), words * 8, "internal node value mask");
    walk_compressed_values(uint64_t(words) * 64, values.data(), words, kind, half, compression);
    for (uint32_t w = 0; w < words; ++w)
        for (uint64_t bits = child[w]; bits; bits &= bits - 1) {
            if (log2dim == 5) {
                walk_internal(4, kind, half, compression);
            } else {
                leaf_mask m;
                bytes(m.data(), sizeof m, "leaf value mask");
                leaves_.push_back(m);
            }
        }
}

/* io::readCompressedValues of `count` values under `mask` (words 64-bit words). */
void walker::walk_compressed_values(uint64_t count, const uint64_t *mask, uint32_t words, const tree_kind &kind,
                                    bool half, uint32_t compression)
{
    const int8_t meta = value<int8_t>("compressed values");
    if (meta < 0 || meta > 6)
        fail("corrupt compressed values: metadata byte %d (0-6)", int(meta));
    if (meta == 2 || meta == 4 || meta == 5) /* one or two inactive values, stored whole */
        skip(uint64_t(kind.value_bytes) * (meta == 5 ? 2 : 1), "inactive values");
    if (meta == 3 || meta == 4 || meta == 5) /* the selection mask */
        skip(uint64_t(words) * 8, "selection mask");
    uint64_t n = count;
    if ((compression & openvdb::io::COMPRESS_ACTIVE_MASK) && meta != 6)
        n = count_on(mask, words); /* only the active values are stored */
    if (half && kind.half_bytes) {
        if (n > 0) /* HalfReader reads nothing at all for no values */
            walk_chunk(n * kind.half_bytes, compression);
    } else {
        walk_chunk(n * kind.value_bytes, compression);
    }
}

/* io::readData: blosc wins over zip; either has an int64 size prefix, negative for raw. */
void walker::walk_chunk(uint64_t expected, uint32_t compression)
{
    if (!(compression & (openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ZIP))) {
        skip(expected, "values");
        return;
    }
    const char *codec = (compression & openvdb::io::COMPRESS_BLOSC) ? "blosc" : "zip";
    const int64_t stated = value<int64_t>("chunk size");
    if (stated <= 0) {
        const uint64_t raw = uint64_t(0) - uint64_t(stated);
        if (raw != expected)
            fail("an uncompressed %s chunk states %" PRIu64 " bytes where %" PRIu64 " belong", codec, raw, expected);
        skip(raw, "uncompressed chunk");
    } else if (uint64_t(stated) > left()) {
        fail("a %s chunk states %" PRId64 " bytes, %" PRIu64 " are left", codec, stated, left());
    } else if (compression & openvdb::io::COMPRESS_BLOSC) {
        walk_blosc_header(uint64_t(stated), expected, false);
    } else {
        skip(uint64_t(stated), "zip chunk");
    }
}

/* A blosc block of `stated` bytes: c-blosc trusts its header's compressed size (it is given
 * no buffer length), so the header must state exactly the block, and the bytes it
 * decompresses to exactly what OpenVDB expects — or, where OpenVDB's point compression
 * wrote it (`padded`: delayed-load metadata), the 128 bytes it pads shorter input to. */
void walker::walk_blosc_header(uint64_t stated, uint64_t expected, bool padded)
{
    if (stated < blosc_header_bytes || stated > left())
        fail("a blosc block of %" PRIu64 " bytes (%" PRIu64 " left, the header alone is %" PRIu32 ")", stated,
             left(), blosc_header_bytes);
    unsigned char h[blosc_header_bytes];
    bytes(h, sizeof h, "blosc header");
    auto le32 = [&](int at) {
        return uint32_t(h[at]) | uint32_t(h[at + 1]) << 8 | uint32_t(h[at + 2]) << 16 | uint32_t(h[at + 3]) << 24;
    };
    const uint32_t nbytes = le32(4), cbytes = le32(12);
    const uint32_t pad = uint32_t(openvdb::compression::BLOSC_PAD_BYTES);
    if (cbytes != stated || (nbytes != expected && !(padded && nbytes == pad && expected <= pad)))
        fail("a blosc block of %" PRIu64 " bytes whose header states %" PRIu32 " compressed bytes of %" PRIu32
             " (%" PRIu64 " belong)",
             stated, cbytes, nbytes, expected);
    skip(stated - blosc_header_bytes, "blosc block");
}

/* Tree::readBuffers: each leaf in topology order. */
void walker::walk_buffers(const tree_kind &kind, bool half, uint32_t compression)
{
    for (const leaf_mask &topology : leaves_) {
        if (kind.leaf == LEAF_MASK) {
            skip(sizeof(leaf_mask) + 12, "mask leaf"); /* its mask, its origin */
            continue;
        }
        leaf_mask m;
        bytes(m.data(), sizeof m, "leaf value mask");
        if (m != topology)
            fail("a leaf's value mask in its buffers differs from the one in its topology");
        if (kind.leaf == LEAF_BOOL)
            skip(12 + sizeof(leaf_mask), "bool leaf"); /* origin, values */
        else
            walk_compressed_values(512, m.data(), leaf_mask_words, kind, half, compression);
    }
}

} // namespace

extern "C" skin_result_t skin_vdb_scan_file(skin_context_t *ctx, const char *path)
{
    std::FILE *f = std::fopen(path, "rb");
    if (!f)
        return skin_error(ctx, SKIN_ERR_NOT_FOUND, "%s: no such file", path);
    uint64_t size = 0;
    if (fseeko(f, 0, SEEK_END) == 0) {
        const off_t end = ftello(f);
        size = end > 0 ? uint64_t(end) : 0;
    }
    std::rewind(f);
    std::string what;
    try {
        walker(f, size).walk_file();
    } catch (const refusal &r) {
        what = r.what;
    } catch (const std::bad_alloc &) {
        what = "its structure needs more memory than there is";
    } catch (const std::exception &e) {
        what = e.what();
        for (char &c : what)
            if (c == '\n' || c == '\r')
                c = ' ';
    }
    std::fclose(f);
    if (!what.empty())
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: %s", path, what.c_str());
    return SKIN_OK;
}
