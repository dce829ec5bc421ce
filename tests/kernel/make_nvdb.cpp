/*
 * make_nvdb.cpp — writes the analytic NanoVDB fixtures test_voxel reads (test tool only).
 *
 * Usage: make_nvdb DIR. Writes into DIR:
 *   sphere.nvdb       sdf, melanin, blend (one segment) + hemoglobin (a second segment):
 *                     the required grids of a voxel-mode skin, over a sphere;
 *   sphere_full.nvdb  the same four plus the optional thickness and oxygenation grids,
 *                     in one segment;
 *   int_grid.nvdb     a well-formed file whose only grid is an Int32 grid (not float);
 *   bad_melanin.nvdb  sphere.nvdb's grids with one melanin voxel set to 1.5.
 *
 * The fields, in scene units (the test uses unit_mm = 0.1, so one unit is 0.1 mm and the
 * default 0.1 mm epidermis is one unit thick). d = x - SPHERE_CENTER:
 *   sdf         |d| - SPHERE_RADIUS, voxel 0.5, active within 3 voxels of the surface,
 *               background ±1.5 (flood-filled inside: deep points read -1.5);
 *   melanin     0.30 + 0.012 dx - 0.006 dy + 0.009 dz   \  voxel 0.5 (the sdf's
 *   blend       0.50 + 0.015 dx + 0.010 dy - 0.012 dz    | transform), set within
 *   thickness   0.10 + 0.002 dz (mm)                    /  4 voxels of the surface;
 *   hemoglobin  0.05 + 0.002 dx + 0.003 dy - 0.001 dz   \  voxel 1.0, origin shifted by
 *   oxygenation 0.70 + 0.010 dx                         /  its own origin, set where
 *                                                          -6 <= |d| - R <= 1;
 * backgrounds are the fields' values at the centre (the texture-mean convention). Index
 * coordinates stay positive and inside one lower node (small files, non-trivial origins). The
 * formulas are repeated in test_voxel.c; both sides must change together.
 */
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include <nanovdb/NanoVDB.h>
#include <nanovdb/util/GridBuilder.h>
#include <nanovdb/util/IO.h>

namespace {

const double SPHERE_CENTER[3] = {0.3, -0.2, 0.1};
const double SPHERE_RADIUS = 8.0;
const double SHELL_VOXEL = 0.5;
const nanovdb::Vec3d SHELL_ORIGIN(-15.57, -16.27, -15.85); // centre near voxel (32, 32, 32)
const double DERMIS_VOXEL = 1.0;
const nanovdb::Vec3d DERMIS_ORIGIN(-19.45, -19.8, -20.2); // centre near voxel (20, 20, 20)

struct Offset {
    double x, y, z, distance; // offset from the centre and signed distance to the surface
};

Offset offset_at(const nanovdb::Coord &ijk, double voxel, const nanovdb::Vec3d &origin)
{
    Offset o;
    o.x = ijk[0] * voxel + origin[0] - SPHERE_CENTER[0];
    o.y = ijk[1] * voxel + origin[1] - SPHERE_CENTER[1];
    o.z = ijk[2] * voxel + origin[2] - SPHERE_CENTER[2];
    o.distance = std::sqrt(o.x * o.x + o.y * o.y + o.z * o.z) - SPHERE_RADIUS;
    return o;
}

nanovdb::CoordBBox index_box(double voxel, const nanovdb::Vec3d &origin, double margin)
{
    nanovdb::Coord lo, hi;
    for (int a = 0; a < 3; a++) {
        lo[a] = int(std::floor((SPHERE_CENTER[a] - SPHERE_RADIUS - margin - origin[a]) / voxel)) - 1;
        hi[a] = int(std::ceil((SPHERE_CENTER[a] + SPHERE_RADIUS + margin - origin[a]) / voxel)) + 1;
    }
    return nanovdb::CoordBBox(lo, hi);
}

using Handle = nanovdb::GridHandle<nanovdb::HostBuffer>;

Handle make_sdf()
{
    const float band = float(3.0 * SHELL_VOXEL);
    nanovdb::GridBuilder<float> builder(band, nanovdb::GridClass::LevelSet);
    auto func = [&](const nanovdb::Coord &ijk) -> float {
        double d = offset_at(ijk, SHELL_VOXEL, SHELL_ORIGIN).distance;
        return std::fabs(d) <= band ? float(d) : (d > 0.0 ? band : -band);
    };
    builder(func, index_box(SHELL_VOXEL, SHELL_ORIGIN, 2.0 * band), float(SHELL_VOXEL));
    builder.sdfToLevelSet();
    return builder.getHandle<>(SHELL_VOXEL, SHELL_ORIGIN, "sdf");
}

/* A linear field set where `lo <= distance <= hi`, elsewhere the background. */
template <typename Field>
Handle make_band_field(const char *name, Field field, double voxel, const nanovdb::Vec3d &origin, double lo, double hi)
{
    const float background = float(field(0.0, 0.0, 0.0));
    nanovdb::GridBuilder<float> builder(background, nanovdb::GridClass::FogVolume);
    auto acc = builder.getAccessor();
    const nanovdb::CoordBBox box = index_box(voxel, origin, 2.0);
    for (auto it = box.begin(); it; ++it) {
        Offset o = offset_at(*it, voxel, origin);
        if (o.distance >= lo && o.distance <= hi)
            acc.setValue(*it, float(field(o.x, o.y, o.z)));
    }
    return builder.getHandle<>(voxel, origin, name);
}

double melanin(double x, double y, double z) { return 0.30 + 0.012 * x - 0.006 * y + 0.009 * z; }
double blend(double x, double y, double z) { return 0.50 + 0.015 * x + 0.010 * y - 0.012 * z; }
double thickness(double, double, double z) { return 0.10 + 0.002 * z; }
double hemoglobin(double x, double y, double z) { return 0.05 + 0.002 * x + 0.003 * y - 0.001 * z; }
double oxygenation(double x, double, double) { return 0.70 + 0.010 * x; }
double bad_melanin(double x, double y, double z)
{
    return std::fabs(x - 8.0) < 0.3 && std::fabs(y) < 0.3 && std::fabs(z) < 0.3 ? 1.5 : melanin(x, y, z);
}

Handle shell_field(const char *name, double (*field)(double, double, double))
{
    return make_band_field(name, field, SHELL_VOXEL, SHELL_ORIGIN, -4.0 * SHELL_VOXEL, 4.0 * SHELL_VOXEL);
}

Handle dermis_field(const char *name, double (*field)(double, double, double))
{
    return make_band_field(name, field, DERMIS_VOXEL, DERMIS_ORIGIN, -6.0, 1.0);
}

Handle make_int_grid()
{
    nanovdb::GridBuilder<int32_t> builder(0);
    auto acc = builder.getAccessor();
    for (int i = 0; i < 20; i++)
        acc.setValue(nanovdb::Coord(i, 2 * i, 20 - i), i + 1);
    return builder.getHandle<>(1.0, nanovdb::Vec3d(0.0), "closest_face");
}

void write(const std::string &path, const std::vector<Handle> &segment_a, const std::vector<Handle> &segment_b)
{
    std::ofstream os(path, std::ios::out | std::ios::binary | std::ios::trunc);
    if (!os)
        throw std::runtime_error("cannot open " + path);
    nanovdb::io::writeGrids<nanovdb::HostBuffer, std::vector>(os, segment_a);
    if (!segment_b.empty())
        nanovdb::io::writeGrids<nanovdb::HostBuffer, std::vector>(os, segment_b);
    if (!os)
        throw std::runtime_error("cannot write " + path);
}

} // namespace

int main(int argc, char **argv)
{
    if (argc != 2) {
        std::fprintf(stderr, "usage: make_nvdb DIR\n");
        return 2;
    }
    const std::string dir = argv[1];
    try {
        std::vector<Handle> shell, dermis, full, bad;
        shell.push_back(make_sdf());
        shell.push_back(shell_field("melanin", melanin));
        shell.push_back(shell_field("blend", blend));
        dermis.push_back(dermis_field("hemoglobin", hemoglobin));
        write(dir + "/sphere.nvdb", shell, dermis);

        full.push_back(make_sdf());
        full.push_back(shell_field("melanin", melanin));
        full.push_back(shell_field("blend", blend));
        full.push_back(dermis_field("hemoglobin", hemoglobin));
        full.push_back(shell_field("thickness", thickness));
        full.push_back(dermis_field("oxygenation", oxygenation));
        write(dir + "/sphere_full.nvdb", full, {});

        std::vector<Handle> ints;
        ints.push_back(make_int_grid());
        write(dir + "/int_grid.nvdb", ints, {});

        bad.push_back(make_sdf());
        bad.push_back(shell_field("melanin", bad_melanin));
        bad.push_back(shell_field("blend", blend));
        bad.push_back(dermis_field("hemoglobin", hemoglobin));
        write(dir + "/bad_melanin.nvdb", bad, {});
    } catch (const std::exception &e) {
        std::fprintf(stderr, "make_nvdb: error: %s\n", e.what());
        return 1;
    }
    return 0;
}
