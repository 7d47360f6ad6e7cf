// Writes brume's small OpenVDB test files and, for each, a JSON dump of what the OpenVDB library
// itself reads back from the file (type, class, background, transform, active voxel count, leaf
// count and a few hundred sampled voxels: active, inactive, tiles at every level, outside points).
//
// Build and run from this directory (Debian: libopenvdb-dev):
//   g++ -O1 -std=c++17 make_vdb.cpp -o make_vdb -lopenvdb -ltbb -lImath-3_1 && ./make_vdb
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

using namespace openvdb;

static std::string num(double v) {
    if (std::isnan(v)) return "\"nan\"";
    if (std::isinf(v)) return v > 0 ? "\"inf\"" : "\"-inf\"";  // e.g. 123456.7 saved as half
    char b[64];
    std::snprintf(b, sizeof b, "%.17g", v);
    return b;
}
static std::string js(float v) { return num(v); }
static std::string js(double v) { return num(v); }
static std::string js(int32_t v) { return std::to_string(v); }
static std::string js(int64_t v) { return std::to_string(v); }
static std::string js(bool v) { return v ? "true" : "false"; }
static std::string js(const Vec3s& v) { return "[" + num(v[0]) + ", " + num(v[1]) + ", " + num(v[2]) + "]"; }
static std::string js(const Vec3d& v) { return "[" + num(v[0]) + ", " + num(v[1]) + ", " + num(v[2]) + "]"; }
static std::string js(const Coord& c) {
    return "[" + std::to_string(c.x()) + ", " + std::to_string(c.y()) + ", " + std::to_string(c.z()) + "]";
}

template <typename GridT>
static std::string dumpGrid(const GridT& g, const std::string& name) {
    using TreeT = typename GridT::TreeType;
    const TreeT& tree = g.tree();
    auto acc = g.getConstAccessor();
    std::ostringstream o;
    std::vector<std::pair<Coord, std::string>> pts;
    // Leaf voxels: up to 5 active ones and 5 strided ones (mostly inactive) per leaf.
    for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
        int on = 0;
        for (auto it = leaf->cbeginValueOn(); it && on < 5; ++it, ++on) pts.push_back({it.getCoord(), "voxel_on"});
        for (Index i = 0; i < 512; i += 107) {
            Coord c = leaf->offsetToGlobalCoord(i);
            pts.push_back({c, leaf->isValueOn(i) ? "voxel_on" : "leaf_off"});
        }
    }
    // Tiles: every active tile, every 4000th inactive one; corners and centre of each.
    size_t inactive = 0;
    for (auto it = tree.cbeginValueAll(); it; ++it) {
        if (it.isVoxelValue()) continue;
        if (!it.isValueOn() && (inactive++ % 4000) != 0) continue;
        CoordBBox bb;
        it.getBoundingBox(bb);
        std::string kind = std::string(it.isValueOn() ? "tile_on" : "tile_off") + "_depth" + std::to_string(it.getDepth());
        pts.push_back({bb.min(), kind});
        pts.push_back({bb.max(), kind});
        pts.push_back({(bb.min() + bb.max()) >> 1, kind});
    }
    CoordBBox bb;
    const bool any = tree.evalActiveVoxelBoundingBox(bb);
    const Coord far[] = {Coord(1000000, -2000000, 3000000), Coord(-70000, 5, 9), Coord(-1, -1, -1),
                         Coord(2147483000, -2147483000, 0)};
    for (const Coord& c : far) pts.push_back({c, "far"});
    if (any) {
        pts.push_back({bb.min().offsetBy(-1), "far"});
        pts.push_back({bb.max().offsetBy(1), "far"});
    }
    o << "  {\n   \"name\": \"" << name << "\",\n   \"value_type\": \"" << g.valueType() << "\",\n";
    o << "   \"grid_class\": \"" << GridBase::gridClassToString(g.getGridClass()) << "\",\n";
    o << "   \"background\": " << js(g.background()) << ",\n";
    o << "   \"saved_as_half\": " << js(g.saveFloatAsHalf()) << ",\n";
    o << "   \"active_voxel_count\": " << tree.activeVoxelCount() << ",\n";
    o << "   \"leaf_count\": " << tree.leafCount() << ",\n";
    if (any) o << "   \"index_bbox\": [" << js(bb.min()) << ", " << js(bb.max()) << "],\n";
    o << "   \"transform_type\": \"" << g.transform().mapType() << "\",\n";
    o << "   \"index_to_world\": [";
    const Coord tc[] = {Coord(0, 0, 0), Coord(1, 2, 3), Coord(10, -5, 7)};
    for (int i = 0; i < 3; ++i) {
        Vec3d w = g.transform().indexToWorld(tc[i]);
        o << (i ? ", " : "") << "{\"ijk\": " << js(tc[i]) << ", \"xyz\": " << js(w) << "}";
    }
    o << "],\n   \"samples\": [\n";
    for (size_t i = 0; i < pts.size(); ++i) {
        const Coord& c = pts[i].first;
        o << "    {\"ijk\": " << js(c) << ", \"value\": " << js(acc.getValue(c)) << ", \"active\": "
          << js(acc.isValueOn(c)) << ", \"kind\": \"" << pts[i].second << "\"}" << (i + 1 < pts.size() ? ",\n" : "\n");
    }
    o << "   ]\n  }";
    return o.str();
}

template <typename T>
static bool tryDump(const GridBase::Ptr& base, const std::string& name, std::string& out) {
    if (auto g = GridBase::grid<T>(base)) {
        out = dumpGrid(*g, name);
        return true;
    }
    return false;
}

// Writes `grids` to `stem`.vdb with compression `flags`, reads it back, dumps `stem`.json.
static void writeAndDump(const std::string& stem, GridPtrVec grids, uint32_t flags) {
    {
        io::File f(stem + ".vdb");
        f.setCompression(flags);
        f.write(grids);
        f.close();
    }
    io::File f(stem + ".vdb");
    f.open();
    std::ostringstream o;
    o << "{\n \"file\": \"" << stem << ".vdb\",\n \"generator\": \"make_vdb.cpp (OpenVDB "
      << OPENVDB_LIBRARY_VERSION_STRING << ")\",\n \"file_metadata\": {},\n \"grids\": [\n";
    auto all = f.getGrids();
    std::map<std::string, int> seen, total;
    for (auto& g : *all) total[g->getName()]++;
    for (size_t i = 0; i < all->size(); ++i) {
        GridBase::Ptr g = (*all)[i];
        std::string name = g->getName();
        if (total[name] > 1) name += "[" + std::to_string(seen[g->getName()]++) + "]";
        std::string s;
        bool ok = tryDump<FloatGrid>(g, name, s) || tryDump<DoubleGrid>(g, name, s) ||
                  tryDump<Int32Grid>(g, name, s) || tryDump<Int64Grid>(g, name, s) ||
                  tryDump<BoolGrid>(g, name, s) || tryDump<MaskGrid>(g, name, s) ||
                  tryDump<Vec3SGrid>(g, name, s) || tryDump<Vec3DGrid>(g, name, s);
        if (!ok) std::fprintf(stderr, "cannot dump %s\n", name.c_str());
        o << s << (i + 1 < all->size() ? ",\n" : "\n");
    }
    o << " ]\n}\n";
    std::ofstream(stem + ".json") << o.str();
}

// Float grid whose leaves provoke every active-mask mode, plus tiles at all three levels.
static FloatGrid::Ptr modesGrid() {
    const float bg = 0.5f;
    auto g = FloatGrid::create(bg);
    g->setName("modes");
    g->setGridClass(GRID_UNKNOWN);  // fog volumes and level sets lose ZIP on write
    auto acc = g->getAccessor();
    // Each leaf: active voxels on a diagonal, inactive ones filled by rule `mode`.
    auto leaf = [&](Coord o, int mode) {
        for (int i = 0; i < 512; ++i) {
            Coord c = o + Coord(i >> 6, (i >> 3) & 7, i & 7);
            float v;
            switch (mode) {
                case 0: v = bg; break;
                case 1: v = -bg; break;
                case 2: v = 7.25f; break;
                case 3: v = (i % 3) ? bg : -bg; break;
                case 4: v = (i % 5) ? bg : 3.0f; break;
                case 5: v = (i % 2) ? 2.0f : 3.0f; break;
                default: v = float(i % 7) * 0.125f; break;
            }
            acc.setValueOff(c, v);
        }
        for (int i = 0; i < 512; i += 29) acc.setValueOn(o + Coord(i >> 6, (i >> 3) & 7, i & 7), 0.1f * i - 3.0f + mode);
    };
    for (int m = 0; m <= 6; ++m) leaf(Coord(8 * m, 0, 0), m);
    for (int i = 0; i < 512; ++i) acc.setValueOn(Coord(96 + (i >> 6), 8 + ((i >> 3) & 7), (i & 7)), 1.0f / (1 + i));
    g->tree().addTile(1, Coord(64, 64, 64), 1.5f, true);
    g->tree().addTile(1, Coord(72, 64, 64), -2.0f, false);
    g->tree().addTile(2, Coord(128, 0, 0), 2.5f, true);
    g->tree().addTile(2, Coord(256, 0, 0), 3.5f, false);
    g->tree().addTile(3, Coord(4096, 0, 0), 4.5f, true);
    g->tree().addTile(3, Coord(-4096, 0, 0), 5.5f, false);
    g->setTransform(math::Transform::createLinearTransform(0.25));
    return g;
}

// A grid of value type T with a few leaves, two inactive values, tiles at levels 1 and 2.
template <typename GridT>
static typename GridT::Ptr typedGrid(const std::string& name, typename GridT::ValueType bg,
                                     typename GridT::ValueType a, typename GridT::ValueType b,
                                     typename GridT::ValueType c) {
    auto g = GridT::create(bg);
    g->setName(name);
    g->setGridClass(GRID_UNKNOWN);
    auto acc = g->getAccessor();
    for (int i = 0; i < 512; ++i) acc.setValueOff(Coord(i >> 6, (i >> 3) & 7, i & 7), (i % 2) ? a : b);
    for (int i = 0; i < 512; i += 7) acc.setValueOn(Coord(i >> 6, (i >> 3) & 7, i & 7), (i % 3) ? c : a);
    for (int i = 0; i < 90; i += 3) acc.setValueOn(Coord(20 + i % 7, 30 + i % 5, 100 - i % 6), c);
    acc.setValueOn(Coord(1000, 2000, 3000), b);
    g->tree().addTile(1, Coord(64, 64, 64), c, true);
    g->tree().addTile(2, Coord(128, 0, 0), b, true);
    g->tree().addTile(2, Coord(256, 128, 0), a, false);
    g->setTransform(math::Transform::createLinearTransform(0.5));
    return g;
}

static MaskGrid::Ptr maskGrid() {
    auto g = MaskGrid::create(false);
    g->setName("mask");
    auto acc = g->getAccessor();
    for (int i = 0; i < 400; i += 3) acc.setValueOn(Coord(i % 13, i % 29 + 10, i % 7));
    g->tree().addTile(1, Coord(64, 64, 64), true, true);
    g->tree().addTile(2, Coord(128, 0, 0), true, true);
    return g;
}

// `which`: 0 = all eight types, 1 = double/int64/bool/vec3d, 2 = the floating-point types.
static GridPtrVec typedGrids(bool half, int which) {
    GridPtrVec all, v;
    auto& w = all;
    w.push_back(typedGrid<DoubleGrid>("double", 0.25, 1.0 / 3.0, -2.5e-7, 123456.789012345));
    w.push_back(typedGrid<Int32Grid>("int32", -7, 11, 2147483647, -2147483647));
    w.push_back(typedGrid<Int64Grid>("int64", 5, -9, (int64_t(1) << 40) + 3, -(int64_t(1) << 50)));
    w.push_back(typedGrid<BoolGrid>("bool", false, true, false, true));
    w.push_back(maskGrid());
    w.push_back(typedGrid<Vec3SGrid>("vec3s", Vec3s(0, 0, 1), Vec3s(1, -2, 3.5f), Vec3s(0.1f, 0.2f, 0.3f), Vec3s(-4, 5e-3f, 6)));
    w.push_back(typedGrid<Vec3DGrid>("vec3d", Vec3d(0, 1, 0), Vec3d(1.0 / 3, -2, 3.5), Vec3d(0.1, 0.2, 0.3), Vec3d(-4, 5e-3, 6e10)));
    w.push_back(typedGrid<FloatGrid>("float", 0.0f, 1.0f / 3, -0.75f, 1e-5f));
    const char* pick[3] = {"double int32 int64 bool mask vec3s vec3d float", "double int64 bool vec3d",
                           "double vec3s vec3d float"};
    for (auto& g : all) {
        if (std::string(" ") .append(pick[which]).append(" ").find(" " + g->getName() + " ") == std::string::npos) continue;
        g->setSaveFloatAsHalf(half);
        v.push_back(g);
    }
    return v;
}

static GridPtrVec mapGrids() {
    GridPtrVec v;
    auto add = [&](const std::string& name, math::MapBase::Ptr map) {
        auto g = FloatGrid::create(0.0f);
        g->setName(name);
        g->setGridClass(GRID_FOG_VOLUME);
        g->tree().setValueOn(Coord(1, 2, 3), 1.0f);
        g->tree().setValueOn(Coord(5, 7, 0), 2.0f);
        g->setTransform(math::Transform::Ptr(new math::Transform(map)));
        v.push_back(g);
    };
    add("uniform_scale", math::MapBase::Ptr(new math::UniformScaleMap(0.2)));
    add("scale", math::MapBase::Ptr(new math::ScaleMap(Vec3d(0.1, 0.2, 0.3))));
    add("scale_translate", math::MapBase::Ptr(new math::ScaleTranslateMap(Vec3d(0.1, 0.2, 0.3), Vec3d(1, -2, 3))));
    add("uniform_scale_translate", math::MapBase::Ptr(new math::UniformScaleTranslateMap(0.3, Vec3d(-1, 2.5, 0))));
    add("translation", math::MapBase::Ptr(new math::TranslationMap(Vec3d(10, 20, -30))));
    math::Mat4d m = math::Mat4d::identity();
    m.preScale(Vec3d(0.5, 1.5, 2.0));
    m.preRotate(math::X_AXIS, 0.3);
    m.preRotate(math::Z_AXIS, -1.1);
    m.preShear(math::X_AXIS, math::Y_AXIS, 0.2);
    m.setTranslation(Vec3d(4, -5, 6));
    add("affine", math::MapBase::Ptr(new math::AffineMap(m)));
    add("unitary", math::MapBase::Ptr(new math::UnitaryMap(Vec3d(1, 2, 3), 0.7)));
    return v;
}

int main() {
    openvdb::initialize();
    using namespace io;
    const std::pair<const char*, uint32_t> comps[] = {
        {"none", COMPRESS_NONE}, {"mask", COMPRESS_ACTIVE_MASK}, {"zip", COMPRESS_ZIP},
        {"zip_mask", COMPRESS_ZIP | COMPRESS_ACTIVE_MASK}, {"blosc", COMPRESS_BLOSC},
        {"blosc_mask", COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK}};
    for (auto& c : comps) {
        for (int half = 0; half < 2; ++half) {
            // Keep the set small: raw node values cost 128 KB, and half only needs the mask modes.
            if (half && !(c.second & COMPRESS_ACTIVE_MASK)) continue;
            auto g = modesGrid();
            g->setSaveFloatAsHalf(half);
            writeAndDump(std::string("modes_") + (half ? "half_" : "float_") + c.first, {g}, c.second);
        }
    }
    writeAndDump("types_blosc_mask", typedGrids(false, 0), COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK);
    writeAndDump("types_zip_mask", typedGrids(false, 1), COMPRESS_ZIP | COMPRESS_ACTIVE_MASK);
    writeAndDump("types_half_blosc_mask", typedGrids(true, 2), COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK);
    writeAndDump("maps", mapGrids(), COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK);
    {
        // Several grids, a duplicate name and an instance sharing the first grid's tree.
        auto a = typedGrid<FloatGrid>("density", 0.0f, 0.0f, 0.0f, 0.75f);
        a->setGridClass(GRID_FOG_VOLUME);
        auto b = typedGrid<FloatGrid>("density", 0.0f, 0.0f, 0.0f, 0.125f);
        auto inst = a->copyGrid();  // shares a's tree
        inst->setName("density_instance");
        inst->setTransform(math::Transform::createLinearTransform(2.0));
        auto t = typedGrid<FloatGrid>("temperature", 0.0f, 0.0f, 0.0f, 300.0f);
        writeAndDump("multi", {a, b, inst, t}, COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK);
    }
    {
        auto ls = tools::createLevelSetSphere<FloatGrid>(3.0f, Vec3f(10.0f, 10.0f, -0.5f), 0.5f, 3.0f);
        ls->setName("ls_sphere");
        ls->setSaveFloatAsHalf(true);
        writeAndDump("levelset_half", {ls}, COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK);
    }
    {
        auto g = FloatGrid::create(0.0f);
        g->setName("frustum");
        g->tree().setValueOn(Coord(1, 1, 1), 1.0f);
        math::BBox<Vec3d> box(Vec3d(0, 0, 0), Vec3d(10, 10, 10));
        g->setTransform(math::Transform::Ptr(new math::Transform(
            math::MapBase::Ptr(new math::NonlinearFrustumMap(box, 0.5, 2.0)))));
        io::File f("frustum.vdb");
        f.write({g});
        f.close();
    }
    return 0;
}
