// Scenes from several particle sets and filled regions (app/src/particle_sets.hpp,
// spam/core/regions.hpp): counts and positions against exact lattice arithmetic, areas and
// volumes against the shapes' formulas within the lattice's boundary error, masses from
// densities, and every refusal (overlaps, empty fills, crossing polygons, terms that assume one
// mass) naming the file and line.
#define BOOST_TEST_MODULE particle_sets
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <numbers>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include <unistd.h>

#include <fmt/format.h>

#include "spam/app/case_loader.hpp"
#include "spam/app/run_case.hpp"
#include "spam/core/regions.hpp"

using namespace spam;

namespace {

template <int D>
Simulation<D> build(const std::string& body) {
  const std::string text = "[case]\nname = \"sets\"\ndimension = " + std::to_string(D) + "\n" + body +
                           "\n[integrator]\ntype = \"rk4\"\ndt = 0.01\n[[stages]]\nname = \"run\"\nduration = 0.01\nthermo_interval = 0.01\n";
  return app::build_simulation<D>(CaseDocument::parse(text, "sets.toml").root());
}

template <int D>
std::string error_of(const std::string& body) {
  try {
    build<D>(body);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// The smallest distance between two particles, brute force.
template <int D>
double closest(const Columns<D>& x) {
  double best = HUGE_VAL;
  for (Eigen::Index i = 0; i < x.cols(); ++i)
    for (Eigen::Index j = i + 1; j < x.cols(); ++j) best = std::min(best, (x.col(i) - x.col(j)).norm());
  return best;
}

// Set "a", a 4 x 4 box at spacing 1, then set "b" with the given keys (spacing 1).
std::string beside_a(const std::string& b) {
  return "\n[[particles]]\ngroup = \"a\"\nspacing = 1.0\nregion = { type = \"box\", lo = [0.0, 0.0], hi = [4.0, 4.0] }\n"
         "[[particles]]\ngroup = \"b\"\n" + b + "\n";
}

}  // namespace

// A box [lo, hi] filled at spacing a holds (hi - lo) / a sites an axis, the first at lo + a/2:
// exactly the square lattice of today's [particles] table, in the same order.
BOOST_AUTO_TEST_CASE(box_fill_is_the_square_lattice) {
  const auto sim = build<2>(R"(
[[particles]]
group = "fluid"
spacing = 0.1
density = 1000.0
region = { type = "box", lo = [0.0, 0.0], hi = [1.0, 2.0] }
)");
  const auto& x = sim.state.x();
  BOOST_REQUIRE_EQUAL(x.cols(), 200);
  BOOST_TEST(x(0, 0) == 0.05, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(x(1, 0) == 0.05, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(x(0, 199) == 0.95, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(x(1, 199) == 1.95, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(x(0, 1) > x(0, 0));  // rows: x fastest
  // One set, one mass: density times the site's area, 1000 * 0.01.
  BOOST_TEST(sim.system.mass() == 10.0, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(sim.system.particles().mass.empty());
  BOOST_TEST(sim.system.particles().group_names == std::vector<std::string>{"fluid"});
  BOOST_TEST(sim.system.box().lo == Vec<2>(0.0, 0.0));
  BOOST_TEST(sim.system.box().hi == Vec<2>(1.0, 2.0));
}

// Triangular and fcc fills: every nearest neighbour at the lattice's spacing, and the counts of
// whole cells (a box of 6 x 4 triangular cells of a by sqrt(3) a holds two sites a cell; an fcc
// box of 3^3 cubic cells four a cell).
BOOST_AUTO_TEST_CASE(triangular_and_fcc_fills) {
  const double a = 0.5;
  const auto tri = build<2>(fmt::format(R"(
[[particles]]
group = "bulk"
lattice = "triangular"
spacing = {}
region = {{ type = "box", lo = [0.0, 0.0], hi = [{}, {}] }}
)",
                                        a, 6 * a, 4 * std::sqrt(3.0) * a));
  BOOST_TEST(tri.state.particles() == 48u);
  BOOST_TEST(closest<2>(tri.state.x()) == a, boost::test_tools::tolerance(1e-12));
  const auto f = build<3>(R"(
[[particles]]
group = "bulk"
lattice = "fcc"
spacing = 1.5
mass = 2.0
region = { type = "box", lo = [0.0, 0.0, 0.0], hi = [4.5, 4.5, 4.5] }
)");
  BOOST_TEST(f.state.particles() == 108u);
  BOOST_TEST(closest<3>(f.state.x()) == 1.5 / std::sqrt(2.0), boost::test_tools::tolerance(1e-12));
  BOOST_TEST(f.system.mass() == 2.0);
}

// Curved shapes: the number of sites N a^D inside approximates the area or volume, within the
// cells the boundary crosses. A curve of length P meets at most 4 (P / a + 1) cells of side a
// (each cell it enters costs a length a or a corner); a surface of area S at most about
// 2 D S / a^2 + a constant: bounds of N - V / a^D, not fitted to the output.
BOOST_AUTO_TEST_CASE(curved_regions_hold_their_area_and_volume) {
  const double a = 0.05, R = 1.0;
  const auto disc = build<2>(R"(
[[particles]]
group = "disc"
spacing = 0.05
region = { type = "disc", centre = [0.0, 0.0], radius = 1.0 }
)");
  const double n_disc = double(disc.state.particles()), area = std::numbers::pi * R * R / (a * a);
  BOOST_TEST_MESSAGE("disc: " << n_disc << " sites against pi R^2 / a^2 = " << area);
  BOOST_TEST(std::abs(n_disc - area) <= 4.0 * (2.0 * std::numbers::pi * R / a + 1.0));
  for (Eigen::Index i = 0; i < disc.state.x().cols(); ++i) BOOST_TEST(disc.state.x().col(i).norm() <= R);

  const auto cyl = build<3>(R"(
[[particles]]
group = "rod"
spacing = 0.1
region = { type = "cylinder", start = [0.0, 0.0, 0.0], end = [0.0, 0.0, 2.0], radius = 0.5 }
)");
  const double b = 0.1, r = 0.5, h = 2.0;
  const double n_cyl = double(cyl.state.particles()), volume = std::numbers::pi * r * r * h / (b * b * b);
  const double surface = (2.0 * std::numbers::pi * r * h + 2.0 * std::numbers::pi * r * r) / (b * b);
  BOOST_TEST_MESSAGE("cylinder: " << n_cyl << " sites against pi r^2 h / a^3 = " << volume);
  BOOST_TEST(std::abs(n_cyl - volume) <= 2.0 * 3.0 * surface + 8.0);
  // A tilted cylinder: the same sites as the axis-aligned one within the same boundary bound.
  const auto tilted = build<3>(R"(
[[particles]]
group = "rod"
spacing = 0.1
region = { type = "cylinder", start = [0.0, 0.0, 0.0], end = [1.2, 1.6, 0.0], radius = 0.5 }
)");
  BOOST_TEST(std::abs(double(tilted.state.particles()) - volume) <= 2.0 * 3.0 * surface + 8.0);
}

// A tank minus its fluid, and the fluid: together exactly the full box's sites, disjoint, at
// two masses. Union and intersection count by inclusion-exclusion on one lattice.
BOOST_AUTO_TEST_CASE(difference_union_and_two_masses) {
  const auto sim = build<2>(R"(
[[particles]]
group = "wall"
spacing = 1.0
density = 1.0
region = { type = "difference", regions = [
  { type = "box", lo = [-3.0, -3.0], hi = [23.0, 15.0] },
  { type = "box", lo = [0.0, 0.0], hi = [20.0, 15.0] } ] }

[[particles]]
group = "fluid"
spacing = 1.0
density = 2.0
velocity = [0.5, 0.0]
region = { type = "box", lo = [0.0, 0.0], hi = [8.0, 10.0] }

[[terms]]
type = "fixed"
groups = "wall"
)");
  const auto& p = sim.system.particles();
  std::size_t wall = 0, fluid = 0;
  for (std::size_t i = 0; i < p.size(); ++i) (p.group[i] == p.group_index("wall") ? wall : fluid)++;
  BOOST_TEST(wall == std::size_t(26 * 18 - 20 * 15));  // the box less the tank's inside
  BOOST_TEST(fluid == 80u);
  BOOST_REQUIRE_EQUAL(p.mass.size(), p.size());
  double total = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    BOOST_TEST(p.mass[i] == (p.group[i] == p.group_index("wall") ? 1.0 : 2.0));
    BOOST_TEST(sim.state.v()(0, Eigen::Index(i)) == (p.group[i] == p.group_index("wall") ? 0.0 : 0.5));
    total += p.mass[i];
  }
  BOOST_TEST(total == double(wall) + 160.0);
  BOOST_TEST(closest<2>(sim.state.x()) == 1.0, boost::test_tools::tolerance(1e-12));

  const auto both = [](const std::string& type) {
    return build<2>(fmt::format(R"(
[[particles]]
group = "g"
spacing = 1.0
region = {{ type = "{}", regions = [ {{ type = "box", lo = [0.0, 0.0], hi = [10.0, 10.0] }},
                                    {{ type = "box", lo = [5.0, 5.0], hi = [15.0, 15.0] }} ] }}
)",
                                type))
        .state.particles();
  };
  BOOST_TEST(both("union") == 175u);  // 100 + 100 - 25
  BOOST_TEST(both("intersection") == 25u);
}

// A polygon: an L of three unit-aligned squares holds exactly their sites; a bow tie (crossing
// edges) is refused, naming the edges.
BOOST_AUTO_TEST_CASE(polygons) {
  const auto l = build<2>(R"(
[[particles]]
group = "l"
spacing = 0.5
region = { type = "polygon", vertices = [[0, 0], [4, 0], [4, 2], [2, 2], [2, 4], [0, 4]] }
)");
  BOOST_TEST(l.state.particles() == std::size_t(3 * 4 * 4 * 1));  // three 2x2 squares, 16 sites each
  const std::string bowtie = error_of<2>(R"(
[[particles]]
group = "l"
spacing = 0.5
region = { type = "polygon", vertices = [[0, 0], [4, 4], [4, 0], [0, 4]] }
)");
  BOOST_TEST_MESSAGE(bowtie);
  BOOST_TEST(contains(bowtie, "sets.toml:"));
  BOOST_TEST(contains(bowtie, "particles[0].region.vertices"));
  BOOST_TEST(contains(bowtie, "expected a simple polygon"));
}

// Several of today's lattices side by side: ids numbered on, bonds offset, groups merged by
// name, masses per set.
BOOST_AUTO_TEST_CASE(lattice_sets_join) {
  const auto sim = build<2>(R"(
[[particles]]
lattice = "square"
columns = 3
rows = 2
group = "left"

[[particles]]
lattice = "square"
columns = 2
rows = 2
origin = [5.0, 0.0]
group = "left"
)");
  const auto& p = sim.system.particles();
  BOOST_TEST(p.size() == 10u);
  BOOST_TEST(p.group_names == std::vector<std::string>{"left"});
  for (std::size_t i = 0; i < p.size(); ++i) BOOST_TEST(p.id[i] == std::int64_t(i));
  BOOST_TEST(sim.system.box().hi[0] == 7.0);
  BOOST_TEST(sim.state.x()(0, 6) == 5.5);
}

BOOST_AUTO_TEST_CASE(refusals_name_file_line_and_key) {
  // Overlapping sets: the later one is blamed, with the earlier one's place.
  const std::string overlap = error_of<2>(beside_a("spacing = 1.0\nregion = { type = \"box\", lo = [2.0, 2.0], hi = [6.0, 6.0] }"));
  BOOST_TEST_MESSAGE(overlap);
  BOOST_TEST(contains(overlap, "sets.toml:9: particles[1]"));
  BOOST_TEST(contains(overlap, "overlaps the set at sets.toml:5: particles[0]"));
  // Touching boxes do not overlap: their sites are a whole spacing apart across the face.
  BOOST_TEST(error_of<2>(beside_a("spacing = 0.5\nregion = { type = \"box\", lo = [4.0, 0.0], hi = [6.0, 4.0] }")) == "");
  const std::string empty = error_of<2>(R"(
[[particles]]
group = "a"
spacing = 1.0
region = { type = "disc", centre = [0.5, 0.5], radius = 0.1 }
)");
  BOOST_TEST(contains(empty, "particles[0].region: no site of the cubic lattice at spacing 1 lies inside the region"));
  BOOST_TEST(contains(error_of<3>(R"(
[[particles]]
group = "a"
spacing = 1.0
region = { type = "disc", centre = [0.5, 0.5, 0.0], radius = 3 }
)"),
                      "a disc is 2-dimensional, but case.dimension = 3"));
  BOOST_TEST(contains(error_of<2>(R"(
[[particles]]
group = "a"
spacing = 1.0
mass = 1.0
density = 2.0
region = { type = "box", lo = [0.0, 0.0], hi = [4.0, 4.0] }
)"),
                      "expected either mass (per particle) or density"));
  BOOST_TEST(contains(error_of<2>(R"(
[[particles]]
group = "a"
spacing = 1.0
region = { type = "box", lo = [0.0, 0.0], hi = [4.0, 4.0], radius = 2 }
)"),
                      "particles[0].region.radius: unknown key"));
  // Unequal masses: a term that assumes one mass (the MD pair force) is refused by name.
  const std::string pair = error_of<2>(beside_a("spacing = 1.0\nmass = 3.0\nregion = { type = \"box\", lo = [5.0, 0.0], hi = [9.0, 4.0] }") + R"(
[[terms]]
type = "pair"
potential = "lucy"
h = 3.0
)");
  BOOST_TEST_MESSAGE(pair);
  BOOST_TEST(contains(pair, "assumes one particle mass, but the particle sets' masses differ"));
  // A lattice with groups of its own cannot be renamed.
  BOOST_TEST(contains(error_of<1>(R"(
[particles]
lattice = "chain"
count = 5
group = "x"
)"),
                      "a group key renames only a lattice of one group"));
}

// The region shapes on their own: surface points inside, outside points out, bounds that hold
// the shape.
BOOST_AUTO_TEST_CASE(region_geometry) {
  const BallRegion<3> ball(Vec<3>(1, 2, 3), 2.0);
  BOOST_TEST(ball.contains(Vec<3>(3, 2, 3)));
  BOOST_TEST(!ball.contains(Vec<3>(3.001, 2, 3)));
  const CylinderRegion cyl(Vec<3>(0, 0, 0), Vec<3>(0, 0, 2), 1.0);
  BOOST_TEST(cyl.contains(Vec<3>(1, 0, 2)));
  BOOST_TEST(!cyl.contains(Vec<3>(0, 0, 2.001)));
  BOOST_TEST(!cyl.contains(Vec<3>(0.8, 0.8, 1)));
  const auto b = CylinderRegion(Vec<3>(0, 0, 0), Vec<3>(3, 4, 0), 1.0).bounds();
  // The end discs reach r sqrt(1 - n_k^2) along each axis: 0.8, 0.6 and 1 for n = (0.6, 0.8, 0).
  BOOST_TEST((b.lo - Vec<3>(-0.8, -0.6, -1.0)).norm() < 1e-12);
  BOOST_TEST((b.hi - Vec<3>(3.8, 4.6, 1.0)).norm() < 1e-12);
  const PolygonRegion square({Vec<2>(0, 0), Vec<2>(1, 0), Vec<2>(1, 1), Vec<2>(0, 1)});
  BOOST_TEST(square.contains(Vec<2>(1, 0.5)));  // on an edge
  BOOST_TEST(square.contains(Vec<2>(0.5, 0.5)));
  BOOST_TEST(!square.contains(Vec<2>(1.5, 0.5)));
  BOOST_TEST(square.crossing().first == -1);
}

namespace {

// Writes an OFF file of the given vertices and triangles (or polygons) to a scratch directory.
std::string write_off(const std::string& name, const std::vector<Vec<3>>& v, const std::vector<std::vector<int>>& faces) {
  const auto path = std::filesystem::temp_directory_path() / fmt::format("spam-sets-{}-{}.off", name, ::getpid());
  std::ofstream out(path);
  out << "OFF\n" << v.size() << " " << faces.size() << " 0\n";
  for (const Vec<3>& p : v) out << fmt::format("{:.17g} {:.17g} {:.17g}\n", p[0], p[1], p[2]);
  for (const auto& f : faces) {
    out << f.size();
    for (const int k : f) out << " " << k;
    out << "\n";
  }
  return path.string();
}

const std::vector<Vec<3>> kCube = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
// The cube's six faces as quads, outward.
const std::vector<std::vector<int>> kCubeQuads = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {2, 3, 7, 6}, {1, 2, 6, 5}, {0, 4, 7, 3}};

std::string mesh_case(const std::string& file, const std::string& extra = "") {
  return fmt::format(R"(
[[particles]]
group = "solid"
spacing = 0.1
region = {{ type = "mesh", file = "{}"{} }}
)",
                     file, extra);
}

// An icosphere of radius r: the octahedron's faces split `levels` times, projected onto the
// sphere.
std::pair<std::vector<Vec<3>>, std::vector<std::vector<int>>> icosphere(double r, int levels) {
  std::vector<Vec<3>> v = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  std::vector<std::vector<int>> f = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    const auto middle = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      if (const auto it = mid.find(key); it != mid.end()) return it->second;
      v.push_back((v[std::size_t(a)] + v[std::size_t(b)]).normalized());
      return mid[key] = int(v.size()) - 1;
    };
    std::vector<std::vector<int>> next;
    for (const auto& t : f) {
      const int ab = middle(t[0], t[1]), bc = middle(t[1], t[2]), ca = middle(t[2], t[0]);
      next.insert(next.end(), {{t[0], ab, ca}, {ab, t[1], bc}, {ca, bc, t[2]}, {ab, bc, ca}});
    }
    f = std::move(next);
  }
  for (Vec<3>& p : v) p *= r;
  return {v, f};
}

}  // namespace

// A closed mesh bounds a region: the unit cube (quads, cut into triangles) holds exactly the
// cubic lattice's 10^3 sites at spacing 0.1; scaled by 2 and shifted, 20^3 in the moved box.
// An icosphere holds the sites of the exact ball but for those between its facets and the
// sphere: at most the sites within the chord's sagitta r (1 - cos(theta)) of the surface, a
// shell of volume 4 pi r^2 s.
BOOST_AUTO_TEST_CASE(closed_meshes_bound_regions) {
  const std::string cube = write_off("cube", kCube, kCubeQuads);
  const auto sim = build<3>(mesh_case(cube));
  BOOST_TEST(sim.state.particles() == 1000u);
  const auto moved = build<3>(mesh_case(cube, ", scale = 2.0, offset = [5.0, 0.0, 0.0]"));
  BOOST_TEST(moved.state.particles() == 8000u);
  BOOST_TEST(moved.system.box().lo == Vec<3>(5.0, 0.0, 0.0));
  BOOST_TEST(moved.system.box().hi == Vec<3>(7.0, 2.0, 2.0));

  const double r = 1.0;
  const auto [v, f] = icosphere(r, 4);  // 2048 faces
  const std::string sphere = write_off("sphere", v, f);
  const auto mesh = build<3>(mesh_case(sphere));
  const auto ball = build<3>(R"(
[[particles]]
group = "solid"
spacing = 0.1
region = { type = "sphere", centre = [0.0, 0.0, 0.0], radius = 1.0 }
)");
  // The longest edge of the level-4 icosphere subtends less than pi/2 / 16 (the octahedron's
  // edge angle halved four times, the projection shortening it): sagitta r (1 - cos(angle / 2)).
  const double angle = std::numbers::pi / 2.0 / 16.0, sagitta = r * (1.0 - std::cos(angle / 2.0));
  const double shell = 4.0 * std::numbers::pi * r * r * sagitta / 1e-3;  // sites in the shell
  const double nm = double(mesh.state.particles()), nb = double(ball.state.particles());
  BOOST_TEST_MESSAGE("icosphere: " << nm << " sites, exact ball " << nb << ", shell " << shell);
  BOOST_TEST(nm <= nb);
  BOOST_TEST(nb - nm <= shell + 4.0 * std::numbers::pi * r * r / 1e-2);  // plus a layer of sites where the shell cuts it
  for (Eigen::Index i = 0; i < mesh.state.x().cols(); ++i) BOOST_TEST(mesh.state.x().col(i).norm() <= r);
}

BOOST_AUTO_TEST_CASE(meshes_that_bound_nothing_are_refused) {
  // An open box: the top face missing.
  std::vector<std::vector<int>> open(kCubeQuads.begin(), kCubeQuads.end());
  open.erase(open.begin() + 1);
  const std::string e_open = error_of<3>(mesh_case(write_off("open", kCube, open)));
  BOOST_TEST_MESSAGE(e_open);
  BOOST_TEST(contains(e_open, "particles[0].region.file"));
  BOOST_TEST(contains(e_open, "the mesh is not closed"));
  // Two cubes through each other in one file.
  std::vector<Vec<3>> two = kCube;
  for (const Vec<3>& p : kCube) two.push_back(p + Vec<3>(0.5, 0.5, 0.5));
  std::vector<std::vector<int>> faces = kCubeQuads;
  for (auto q : kCubeQuads) {
    for (int& k : q) k += 8;
    faces.push_back(q);
  }
  const std::string e_cross = error_of<3>(mesh_case(write_off("crossing", two, faces)));
  BOOST_TEST_MESSAGE(e_cross);
  BOOST_TEST(contains(e_cross, "the mesh intersects itself"));
  BOOST_TEST(contains(error_of<3>(mesh_case("no-such-mesh.stl")), "no-such-mesh.stl: no such file"));
  BOOST_TEST(contains(error_of<2>(mesh_case("x.stl")), "a mesh is 3-dimensional, but case.dimension = 2"));
}

namespace {

std::string scratch_file(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / fmt::format("spam-sets-{}-{}", ::getpid(), name);
  std::ofstream(path) << text;
  return path.string();
}

// An ideal gas that carries the energy equation, for files that set it.
const std::string kGas = R"(
[[terms]]
type = "spam"
h = 3.0
[terms.eos]
type = "ideal_gas"
)";

}  // namespace

// CSV: the header names the columns, rows in order; positions, velocities, masses, groups (names
// or numbers) and a state variable (the gas's energy) land where they belong.
BOOST_AUTO_TEST_CASE(particles_from_csv) {
  const std::string csv = scratch_file("gas.csv", "# a comment\nx, y, vx, vy, mass, group, energy\n"
                                                   "0.5, 0.5, 1.0, 0.0, 2.0, hot, 3.0\n"
                                                   "1.5, 0.5, 0.0, -1.0, 2.0, hot, 3.5\n"
                                                   "2.5, 0.5, 0.0, 0.0, 1.0, 7, 1.0\n");
  const auto sim = build<2>(fmt::format("[[particles]]\nfile = \"{}\"\n", csv) + kGas);
  const auto& p = sim.system.particles();
  BOOST_REQUIRE_EQUAL(p.size(), 3u);
  BOOST_TEST(p.group_names == (std::vector<std::string>{"hot", "group7"}));
  BOOST_TEST(p.mass == (std::vector<double>{2.0, 2.0, 1.0}));
  BOOST_TEST(sim.state.x()(0, 1) == 1.5);
  BOOST_TEST(sim.state.v()(1, 1) == -1.0);
  const auto e = sim.state.field(sim.state.field_index("energy"));
  BOOST_TEST(std::vector<double>(e.begin(), e.end()) == (std::vector<double>{3.0, 3.5, 1.0}));
  BOOST_TEST(sim.system.box().lo == Vec<2>(0.5, 0.5));

  const std::string short_row = error_of<2>(fmt::format("[[particles]]\nfile = \"{}\"\n",
                                                        scratch_file("short.csv", "x,y\n0,0\n1\n")));
  BOOST_TEST(contains(short_row, "short.csv:3: expected 2 values (the header's columns), got 1"));
  BOOST_TEST(contains(error_of<2>(fmt::format("[[particles]]\nfile = \"{}\"\n", scratch_file("word.csv", "x,y\n0,zero\n"))),
                      "word.csv:2: column y: expected a number, got \"zero\""));
  const std::string unknown = error_of<2>(fmt::format("[[particles]]\nfile = \"{}\"\n", scratch_file("temp.csv", "x,y,temperature\n0,0,1\n")) + kGas);
  BOOST_TEST_MESSAGE(unknown);
  BOOST_TEST(contains(unknown, "particles[0].file: column \"temperature\" names no per-particle variable of this case's terms (they carry energy)"));
  BOOST_TEST(contains(error_of<1>(fmt::format("[[particles]]\nfile = \"{}\"\n", scratch_file("flat.csv", "x,y\n0,1\n"))),
                      "particle 0 has y = 1, but case.dimension = 1"));
  BOOST_TEST(contains(error_of<2>("[[particles]]\nfile = \"no-such.csv\"\n"), "no-such.csv: no such file"));
}

// A LAMMPS data file (read_data's format): atoms in id order whatever the file's order, types as
// groups, masses by type, velocities by id, the box.
BOOST_AUTO_TEST_CASE(particles_from_a_lammps_data_file) {
  const std::string data = scratch_file("melt.data", R"(LAMMPS data file written by hand

3 atoms
2 atom types

0.0 4.0 xlo xhi
0.0 5.0 ylo yhi
-0.5 0.5 zlo zhi

Masses

1 1.0
2 3.0

Pair Coeffs # lj/cut

1 1.0 1.0
2 1.0 1.0

Atoms # atomic

3 2 3.0 1.0 0.0
1 1 1.0 1.0 0.0 0 0 0
2 1 2.0 1.0 0.0

Velocities

2 0.0 0.5 0.0
1 0.1 0.0 0.0
3 0.0 0.0 0.0
)");
  const auto sim = build<2>(fmt::format("[[particles]]\nfile = \"{}\"\n", data));
  const auto& p = sim.system.particles();
  BOOST_REQUIRE_EQUAL(p.size(), 3u);
  BOOST_TEST(sim.state.x()(0, 0) == 1.0);
  BOOST_TEST(sim.state.x()(0, 2) == 3.0);
  BOOST_TEST(sim.state.v()(0, 0) == 0.1);
  BOOST_TEST(sim.state.v()(1, 1) == 0.5);
  BOOST_TEST(p.group_names == (std::vector<std::string>{"type1", "type2"}));
  BOOST_TEST(p.mass == (std::vector<double>{1.0, 1.0, 3.0}));
  BOOST_TEST(sim.system.box().lo == Vec<2>(0.0, 0.0));
  BOOST_TEST(sim.system.box().hi == Vec<2>(4.0, 5.0));
  const std::string bonds = error_of<2>(fmt::format("[[particles]]\nfile = \"{}\"\n", scratch_file("bonded.data", "title\n\n1 atoms\n1 atom types\n\n"
                                                                                                                  "Atoms\n\n1 1 0 0 0\n\nBonds\n\n1 1 1 1\n")));
  BOOST_TEST(contains(bonds, "bonded.data:10: section \"Bonds\""));

  // The atom types named: one group a name, each particle in its type's.
  const auto named = build<2>(fmt::format("[[particles]]\nfile = \"{}\"\ntypes = [\"liquid\", \"wall\"]\n", data));
  BOOST_TEST(named.system.particles().group_names == (std::vector<std::string>{"liquid", "wall"}));
  BOOST_TEST(named.system.particles().group == p.group);
  // Two types under one name are one group.
  const auto merged = build<2>(fmt::format("[[particles]]\nfile = \"{}\"\ntypes = [\"all\", \"all\"]\n", data));
  BOOST_TEST(merged.system.particles().group_names == (std::vector<std::string>{"all"}));
  BOOST_TEST(contains(error_of<2>(fmt::format("[[particles]]\nfile = \"{}\"\ntypes = [\"liquid\"]\n", data)),
                      "types: " + data + ": atoms of type 2, but types names 1 type"));
  BOOST_TEST(contains(error_of<2>(fmt::format("[[particles]]\nfile = \"{}\"\ntypes = [\"a\", \"b\"]\ngroup = \"c\"\n", data)),
                      "give group (one for every particle) or types"));
}

// A run goes on from another run's last frame (a .pvd names it): the state read back is the
// state written, bit for bit (the frames hold binary doubles), with the groups by name.
BOOST_AUTO_TEST_CASE(a_run_continues_from_another_runs_last_frame) {
  const auto dir = std::filesystem::temp_directory_path() / fmt::format("spam-sets-frames-{}", ::getpid());
  std::filesystem::remove_all(dir);
  const auto doc = app::load_case(std::filesystem::path(SPAM_SOURCE_DIR) / "cases/shock-tube/case.toml",
                                  {"stages.0.duration=0.01", "stages.0.frame_interval=0.01"});
  app::RunOptions o;
  o.out = dir;
  o.quiet = true;
  BOOST_REQUIRE(app::run_case(doc, o) == "completed");
  Simulation<1> first = app::build_simulation<1>(doc.root());
  Observer<1> quiet;
  BOOST_REQUIRE(run(first, quiet).exit == "completed");
  const auto next = build<1>(fmt::format(R"(
[[particles]]
file = "{}"
[[terms]]
type = "spam"
kernel = "cubic_spline"
h = 0.01
[terms.eos]
type = "ideal_gas"
gamma = 1.4
)",
                                         (dir / "particles.pvd").string()));
  const auto& p = next.system.particles();
  BOOST_REQUIRE_EQUAL(p.size(), first.state.particles());
  BOOST_TEST(p.group_names == first.system.particles().group_names);
  const auto e0 = first.state.field(first.state.field_index("energy"));
  const auto e1 = next.state.field(next.state.field_index("energy"));
  std::size_t same = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {  // first's particle i has id first.id[i]; next's particle k has id k
    const auto k = std::size_t(first.system.particles().id[i]);
    same += next.state.x()(0, Eigen::Index(k)) == first.state.x()(0, Eigen::Index(i)) &&
            next.state.v()(0, Eigen::Index(k)) == first.state.v()(0, Eigen::Index(i)) && e1[k] == e0[i] &&
            p.mass[k] == first.system.mass(i) && p.group_names[p.group[k]] == first.system.particles().group_names[first.system.particles().group[i]];
  }
  BOOST_TEST(same == p.size());
}

// Inputs that once crashed a reader (tests/fuzz/regressions/particle-files and meshes, found by
// tests/fuzz/fuzz_particle_files.cpp and fuzz_mesh.cpp): the exact set, each refused with the
// message recorded here, naming the file. A new regression input must record its own.
BOOST_AUTO_TEST_CASE(fuzz_regressions_are_refused) {
  const std::map<std::string, std::string> expected = {
      // a negative count of atom types, once converted to an unsigned size
      {"particle-files/lammps-types-overflow.data", "atom types"},
      // three strings in a string array of two tuples, which VTK 9.1's reader wrote past
      {"particle-files/vtp-string-count.vtp", "the string array \"group_names\" holds 3 strings, but its NumberOfTuples is 2"},
      // an array type name VTK does not know, for which VTK 9.1's reader used a null array
      {"particle-files/vtp-unknown-type.vtp", "the array \"TimeValue\" has type \"Float28\""},
      // a compressed array's header with no blocks but a last block of 64 bytes, whose wrapped
      // total size sent VTK 9.1's reader to blocks that were not there
      {"particle-files/vtp-no-blocks.vtp", "an array has a broken compression header (0 blocks of 32768 bytes, the last of 64)"},
      // an OBJ face naming vertex 4 of 3 (and one naming vertex 0), which CGAL 5.5's repair indexed
      {"meshes/obj-vertex-zero.obj", "face 1 (counting from 0) names vertex 3 of 3"},
      // a PLY property line before any element line (its keyword "element\\0..."), which CGAL
      // 5.5's reader added to an element that was not there
      {"meshes/ply-property-first.ply", "ply-property-first.ply:4: a property before any element of the PLY header"},
      // a vertex coordinate of type uchar, which CGAL 5.5's reader took for a float
      {"meshes/ply-mixed-coordinate-types.ply", "the vertex coordinate y is of type \"uchar\": expected float or double"},
  };
  const auto root = std::filesystem::path(SPAM_SOURCE_DIR) / "tests/fuzz/regressions";
  std::set<std::string> seen;
  for (const char* kind : {"particle-files", "meshes"}) {
    for (const auto& e : std::filesystem::directory_iterator(root / kind)) {
      const std::string key = std::string(kind) + "/" + e.path().filename().string();
      seen.insert(key);
      const std::string text = std::string(kind) == "meshes" ? mesh_case(e.path().string())
                                                              : fmt::format("[[particles]]\nfile = \"{}\"\n", e.path().string());
      const std::string message = error_of<3>(text);
      BOOST_TEST_MESSAGE(message);
      BOOST_TEST(contains(message, e.path().filename().string()), key);
      const auto it = expected.find(key);
      BOOST_TEST_REQUIRE((it != expected.end()), key << ": a regression input without a recorded outcome");
      BOOST_TEST(contains(message, it->second), key << ": " << message);
    }
  }
  BOOST_TEST(seen.size() == expected.size());
}
