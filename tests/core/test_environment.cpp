// The environment module (core/environment.hpp): US Standard Atmosphere 1976 against its printed tables,
// its layer bases and hydrostatics; the Mars model against its source formulas; inverse-square gravity and
// the NESC case-4 initial state; wind profile, shear, gusts; Dryden turbulence statistics and determinism.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/config/config.hpp"

#include "core/environment.hpp"
#include "tests/support/compare.hpp"

using namespace ppsim;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

namespace {

// The issue's bar for the standard's printed tables. The tables print 5 significant figures (6 for T),
// so their own rounding is at most 5e-5 relative.
constexpr double kTableTol = 1e-4;
// Table 4 prints the layer-base pressures to 7 significant figures: rounding ≤ 5e-7 relative; 1e-6.
constexpr double kLayerBaseTol = 1e-6;
// Same formula evaluated twice (model vs the test's transcription of the source): round-off only.
constexpr double kSameFormulaTol = 1e-12;

// Unit conversions, exact by definition (NIST SP 811): ft, slug, lbf, °R.
constexpr double kFt = 0.3048;
constexpr double kSlug = 14.593902937;
constexpr double kLbf = 4.4482216152605;
constexpr double kRankine = 5.0 / 9.0;

double relErr(double a, double b) { return std::abs(a - b) / std::abs(b); }

// ---------------------------------------------------------------------------------------------------
// US Standard Atmosphere 1976
// ---------------------------------------------------------------------------------------------------

struct TableRow {
  double z;    // geometric altitude [m]
  double t;    // kinetic temperature [K] (NaN: not checked)
  double p;    // [Pa]
  double rho;  // [kg/m^3]
  double a;    // [m/s] (NaN: not checked)
};
constexpr double kNo = std::numeric_limits<double>::quiet_NaN();

// U.S. Standard Atmosphere, 1976 (NOAA-S/T 76-1562 / NASA-TM-X-74335), Table I (geometric altitude,
// SI units), as reproduced in the PDAS "big tables" (pdas.com/bigtables.html). The z = 11019.1 m row is
// the tropopause (H = 11 km geopotential, Table 4: T = 216.65 K, P = 22632 Pa) with ρ = 0.36391 kg/m³.
// The 85 km row checks p and ρ only: the reproduction prints T_M there, not the kinetic T.
const std::vector<TableRow> kTableI = {
    {-1000.0, 294.651, 1.1393e5, 1.3470, 344.11},    {0.0, 288.150, 1.01325e5, 1.2250, 340.29},
    {1000.0, 281.651, 8.9876e4, 1.1117, 336.43},     {5000.0, 255.676, 5.4048e4, 7.3643e-1, 320.55},
    {10000.0, 223.252, 2.6500e4, 4.1351e-1, 299.53}, {11000.0, 216.774, 2.2700e4, 3.6480e-1, 295.15},
    {11019.1, 216.650, 2.2632e4, 3.6391e-1, kNo},    {15000.0, 216.650, 1.2112e4, 1.9476e-1, kNo},
    {20000.0, 216.650, 5.5293e3, 8.8910e-2, 295.07}, {25000.0, 221.552, 2.5492e3, 4.0084e-2, kNo},
    {30000.0, 226.509, 1.1970e3, 1.8410e-2, 301.71}, {40000.0, 250.350, 2.8714e2, 3.9957e-3, 317.19},
    {50000.0, 270.650, 7.9779e1, 1.0269e-3, 329.80}, {60000.0, 247.021, 2.1958e1, 3.0968e-4, 315.07},
    {70000.0, 219.585, 5.2209e0, 8.2829e-5, 297.06}, {80000.0, 198.639, 1.0525e0, 1.8458e-5, 282.54},
    {85000.0, kNo, 4.4568e-1, 8.2195e-6, kNo},       {86000.0, 186.87, 3.7338e-1, 6.958e-6, 274.10},
};

TEST(Us1976, MatchesTableI) {
  double worst = 0.0;
  for (const auto& row : kTableI) {
    SCOPED_TRACE("z = " + std::to_string(row.z) + " m");
    const AtmosphereState s = findUs1976(row.z);
    const auto check = [&](double got, double want, const char* what) {
      if (std::isnan(want)) return;
      const double e = relErr(got, want);
      worst = std::max(worst, e);
      EXPECT_LE(e, kTableTol) << what << ": got " << got << ", table " << want;
    };
    check(s.temperature, row.t, "T");
    check(s.pressure, row.p, "p");
    check(s.density, row.rho, "rho");
    check(s.speed_of_sound, row.a, "a");
  }
  std::printf("[ measured ] US76 vs Table I: worst relative error %.2e (tol %.0e)\n", worst, kTableTol);
}

// Above 80 km the kinetic temperature is T_M · M/M0 (Table 8). Without it T(86 km) = T_M = 186.946 K,
// 4.2e-4 above the table's 186.87 K, which the table check above would catch; here the ratio itself.
TEST(Us1976, KineticTemperatureAbove80kmUsesTable8) {
  const double t_m86 = 214.65 - 0.002 * (findGeopotentialAltitude(86000.0) - 71000.0);  // Eq. (23), layer 6
  EXPECT_NEAR(findUs1976(86000.0).temperature / t_m86, 0.999579, kSameFormulaTol);      // Table 8, 86 km
  const double t_m83 = 214.65 - 0.002 * (findGeopotentialAltitude(83000.0) - 71000.0);
  EXPECT_NEAR(findUs1976(83000.0).temperature / t_m83, 0.999870, kSameFormulaTol);  // Table 8, 83 km
  const double t_m80 = 214.65 - 0.002 * (findGeopotentialAltitude(80000.0) - 71000.0);
  EXPECT_NEAR(findUs1976(80000.0).temperature, t_m80, kSameFormulaTol * t_m80);  // M = M0 up to 80 km
  // Halfway between two Table 8 rows: linear interpolation, (0.999870 + 0.999829)/2 at 83.25 km.
  const double t_m = 214.65 - 0.002 * (findGeopotentialAltitude(83250.0) - 71000.0);
  EXPECT_NEAR(findUs1976(83250.0).temperature / t_m, 0.5 * (0.999870 + 0.999829), kSameFormulaTol);
}

// Table 4: the pressures at the layer bases, from the chained hydrostatic formulas.
TEST(Us1976, LayerBasePressuresMatchTable4) {
  const double table4[] = {101325.0, 22632.06, 5474.889, 868.0187, 110.9063, 66.93887, 3.956420, 0.3733836};
  for (int b = 0; b <= us1976::kLayers; ++b) {
    const double z = findGeometricAltitude(us1976::kLayerBase[b]);
    const double p = findUs1976(std::min(z, us1976::kMaxAltitude)).pressure;
    EXPECT_LE(relErr(p, table4[b]), kLayerBaseTol) << "layer base " << b << ": " << p << " vs " << table4[b];
  }
  // Eq. (18) and its inverse: H(86 km) is the top layer's 84.852 km (to the table's 1 m printing).
  EXPECT_NEAR(findGeopotentialAltitude(86000.0), 84852.0, 0.5);
  EXPECT_NEAR(findGeometricAltitude(findGeopotentialAltitude(12345.0)), 12345.0, 1e-8);
}

TEST(Us1976, TemperatureAndPressureAreContinuousAtLayerBoundaries) {
  // Across 2ε = 2 mm the profiles move by |dT/dz| 2ε ≤ 0.0065 · 2e-3 K and |dp/dz|/p · 2ε ≤ 2e-3/6e3:
  // bounds 1e-7 and 1e-6 relative. A base value off by its 7th digit fails them.
  constexpr double kEps = 1e-3;  // [m]
  constexpr double kTJumpTol = 1e-7, kPJumpTol = 1e-6;
  for (int b = 1; b < us1976::kLayers; ++b) {
    const double z = findGeometricAltitude(us1976::kLayerBase[b]);
    const AtmosphereState lo = findUs1976(z - kEps), hi = findUs1976(z + kEps);
    EXPECT_LE(relErr(hi.temperature, lo.temperature), kTJumpTol) << "boundary " << b;
    EXPECT_LE(relErr(hi.pressure, lo.pressure), kPJumpTol) << "boundary " << b;
  }
  // The Table 8 correction starts smoothly at 80 km too.
  EXPECT_LE(relErr(findUs1976(80000.0 + kEps).temperature, findUs1976(80000.0 - kEps).temperature), kTJumpTol);
}

// Hydrostatics: dp/dz = −ρ g(z), g(z) = g0 (r0/(r0 + z))² (the standard's Eqs. 17-18), by central
// differences with δ = 1 m. Truncation ≈ (δ/H_s)²/6 ≈ 4e-9 at the scale height H_s ≈ 6 km, round-off
// ≈ ε H_s/δ ≈ 1e-12: tolerance 1e-7.
TEST(Us1976, IsHydrostatic) {
  constexpr double kDelta = 1.0;
  constexpr double kHydrostaticTol = 1e-7;
  double worst = 0.0;
  int checked = 0;
  for (double z = us1976::kMinAltitude + 10.0; z < us1976::kMaxAltitude - 10.0; z += 250.0) {
    bool near_boundary = false;
    for (int b = 1; b < us1976::kLayers; ++b)
      near_boundary |= std::abs(z - findGeometricAltitude(us1976::kLayerBase[b])) < 2.0 * kDelta;
    if (near_boundary) continue;
    const double dpdz = (findUs1976(z + kDelta).pressure - findUs1976(z - kDelta).pressure) / (2.0 * kDelta);
    const double r = us1976::kR0 / (us1976::kR0 + z);
    const double want = -findUs1976(z).density * us1976::kG0 * r * r;
    const double e = relErr(dpdz, want);
    worst = std::max(worst, e);
    EXPECT_LE(e, kHydrostaticTol) << "z = " << z;
    ++checked;
  }
  EXPECT_GT(checked, 300);
  std::printf("[ measured ] US76 hydrostatic residual: worst %.2e over %d altitudes (tol %.0e)\n", worst, checked,
              kHydrostaticTol);
}

TEST(Us1976, ThrowsOutsideItsRange) {
  EXPECT_THAT([] { (void)findUs1976(86001.0); },
              ThrowsMessage<std::out_of_range>(AllOf(HasSubstr("86001 m"), HasSubstr("[-5000 m, 86000 m]"))));
  EXPECT_THAT([] { (void)findUs1976(-5001.0); }, ThrowsMessage<std::out_of_range>(HasSubstr("-5001 m")));
  EXPECT_THROW((void)findUs1976(std::nan("")), std::out_of_range);
  EXPECT_NO_THROW((void)findUs1976(-5000.0));
  EXPECT_NO_THROW((void)findUs1976(86000.0));
  // Below 0 the first layer is extrapolated: T = T0 − 6.5 K/km · H.
  EXPECT_NEAR(findUs1976(-5000.0).temperature, 288.15 - 0.0065 * findGeopotentialAltitude(-5000.0), 1e-9);
}

// NESC check case 4 (NASA/TM-2015-218675), t = 0 at 30000 ft: the US76 columns of the tools that solve
// the defining equations (sims 4, 5, 6; they differ among themselves by up to 2e-5).
struct NescRow {
  double altitude_ft = 0, gravity_ft_s2 = 0, sound_ft_s = 0, density_slug_ft3 = 0, pressure_psf = 0, temperature_R = 0;
};
// The file is one of tests/data/validation/nesc (provenance: its README.md). A file that cannot be read, or lacks a
// column, is a fatal failure naming it: call under ASSERT_NO_FATAL_FAILURE.
void readNescFirstRow(const std::string& rel, NescRow& out) {
  const std::string path = std::string(PPSIM_TEST_DATA_DIR) + "/" + rel;
  std::ifstream f(path);
  ASSERT_TRUE(f.good()) << "validation data " << path << ": cannot open";
  std::string header, row;
  std::getline(f, header);
  std::getline(f, row);
  const auto split = [](const std::string& s) {
    std::vector<std::string> cells;
    std::stringstream ss(s);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    return cells;
  };
  const auto names = split(header), values = split(row);
  ASSERT_EQ(values.size(), names.size()) << "validation data " << path << ": no first row of " << names.size() << " cells";
  const std::pair<const char*, double*> columns[] = {
      {"altitudeMsl_ft", &out.altitude_ft},           {"localGravity_ft_s2", &out.gravity_ft_s2},
      {"speedOfSound_ft_s", &out.sound_ft_s},         {"airDensity_slug_ft3", &out.density_slug_ft3},
      {"ambientPressure_lbf_ft2", &out.pressure_psf}, {"ambientTemperature_dgR", &out.temperature_R}};
  for (const auto& [name, value] : columns) {
    const auto it = std::find(names.begin(), names.end(), name);
    ASSERT_NE(it, names.end()) << "validation data " << path << ": no column " << name;
    *value = std::stod(values[static_cast<std::size_t>(it - names.begin())]);
  }
}

TEST(Us1976, MatchesNescCase4InitialAtmosphere) {
  for (const char* sim : {"04", "05", "06"}) {
    SCOPED_TRACE(std::string("sim ") + sim);
    NescRow r;
    ASSERT_NO_FATAL_FAILURE(
        readNescFirstRow(std::string("nesc/Atmos_04_DroppedSphereRoundNonRotation/Atmos_04_sim_") + sim + ".csv", r));
    const AtmosphereState s = findUs1976(r.altitude_ft * kFt);
    EXPECT_LE(relErr(s.temperature, r.temperature_R * kRankine), kTableTol);
    EXPECT_LE(relErr(s.pressure, r.pressure_psf * kLbf / (kFt * kFt)), kTableTol);
    EXPECT_LE(relErr(s.density, r.density_slug_ft3 * kSlug / (kFt * kFt * kFt)), kTableTol);
    EXPECT_LE(relErr(s.speed_of_sound, r.sound_ft_s * kFt), kTableTol);
    std::printf("[ measured ] NESC case 4 sim %s, 30 kft: rel. err T %.1e p %.1e rho %.1e a %.1e (tol %.0e)\n", sim,
                relErr(s.temperature, r.temperature_R * kRankine), relErr(s.pressure, r.pressure_psf * kLbf / (kFt * kFt)),
                relErr(s.density, r.density_slug_ft3 * kSlug / (kFt * kFt * kFt)), relErr(s.speed_of_sound, r.sound_ft_s * kFt),
                kTableTol);
  }
}

// ---------------------------------------------------------------------------------------------------
// Mars and the Atmosphere switch
// ---------------------------------------------------------------------------------------------------

// The NASA Glenn page's formulas, transcribed here independently of the model.
AtmosphereState glennMars(double h) {
  const double t_c = h < 7000.0 ? -31.0 - 0.000998 * h : -23.4 - 0.00222 * h;  // [°C]
  const double p = 0.699 * std::exp(-0.00009 * h);                             // [kPa]
  const double rho = p / (0.1921 * (t_c + 273.1));
  const double t = t_c + 273.15;
  return {t, 1000.0 * p, rho, std::sqrt(1.29 * 192.1 * t)};
}

TEST(MarsGlenn, MatchesItsSourceFormulas) {
  for (double h : {-5000.0, 0.0, 3000.0, 6999.0, 7001.0, 20000.0, 50000.0}) {
    const AtmosphereState got = findMarsGlenn(h), want = glennMars(h);
    EXPECT_NEAR(got.temperature, want.temperature, kSameFormulaTol * want.temperature) << h;
    EXPECT_NEAR(got.pressure, want.pressure, kSameFormulaTol * want.pressure) << h;
    EXPECT_NEAR(got.density, want.density, kSameFormulaTol * want.density) << h;
    EXPECT_NEAR(got.speed_of_sound, want.speed_of_sound, kSameFormulaTol * want.speed_of_sound) << h;
  }
  // Anchors from the page itself: 0.699 kPa and −31 °C at the zero altitude.
  EXPECT_DOUBLE_EQ(findMarsGlenn(0.0).pressure, 699.0);
  EXPECT_DOUBLE_EQ(findMarsGlenn(0.0).temperature, 273.15 - 31.0);
  // The documented inconsistency of the page's 273.1: ρ differs from p/(R T) by ≈ 0.05/T ≈ 2e-4.
  const AtmosphereState s = findMarsGlenn(0.0);
  EXPECT_NEAR(s.density * mars_glenn::kGasConstant * s.temperature / s.pressure, 1.0, 3e-4);
  EXPECT_THROW((void)findMarsGlenn(80001.0), std::out_of_range);
  EXPECT_THROW((void)findMarsGlenn(-10001.0), std::out_of_range);
}

TEST(Atmosphere, DispatchesOnKindAndAddsTheGroundAltitude) {
  Atmosphere atm;
  atm.ground_altitude = 1500.0;
  const double y = 250.0;
  const AtmosphereState us = atm.at(atm.findAltitude(y)), want = findUs1976(1750.0);
  EXPECT_EQ(us.pressure, want.pressure);
  EXPECT_EQ(us.temperature, want.temperature);
  atm.kind = Atmosphere::Kind::Mars;
  EXPECT_EQ(atm.at(atm.findAltitude(y)).density, findMarsGlenn(1750.0).density);
  atm.kind = Atmosphere::Kind::Constant;
  atm.constant = {250.0, 5.0e4, 0.7, 317.0};
  EXPECT_EQ(atm.at(1.0e6).pressure, 5.0e4);  // no range: a constant is a constant
  EXPECT_EQ(atm.at(-1.0e6).density, 0.7);
  // The default constant state is US76 sea level (Table I: 1.2250 kg/m³, 340.29 m/s).
  const Atmosphere def;
  EXPECT_LE(relErr(def.constant.density, findUs1976(0.0).density), kTableTol);
  EXPECT_LE(relErr(def.constant.speed_of_sound, findUs1976(0.0).speed_of_sound), kTableTol);
}

// US76's density at the model's geopotential altitude (Eq. 18), Eqs. (23), (33a/b), (42) transcribed here in long
// double (64-bit significand on x86-64): the reference for the model's series of ρ on 250 m segments
// (core/environment.cpp), whose own error is a few units of the last place of a double. Also the same formulas in
// double, as the model evaluated them before the series.
template <typename R>
R findUs1976DensityByFormula(double altitude) {
  const R g0m0_r = R(us1976::kG0) * R(us1976::kM0) / R(us1976::kRstar);
  const auto pressure = [&](R p0, R t0, R lapse, R dh) {
    return lapse == 0 ? p0 * std::exp(-g0m0_r * dh / t0) : p0 * std::pow(t0 / (t0 + lapse * dh), g0m0_r / lapse);
  };
  const R h = findGeopotentialAltitude(altitude);  // Eq. (18), the model's (its rounding moves ρ by up to 4e-15 at 80 km)
  R t = us1976::kT0, p = us1976::kP0;
  int layer = 0;
  for (; layer + 1 < us1976::kLayers && h >= R(us1976::kLayerBase[layer + 1]); ++layer) {
    const R dh = R(us1976::kLayerBase[layer + 1]) - R(us1976::kLayerBase[layer]);
    p = pressure(p, t, R(us1976::kLapseRate[layer]), dh);
    t += R(us1976::kLapseRate[layer]) * dh;
  }
  const R dh = h - R(us1976::kLayerBase[layer]);
  return pressure(p, t, R(us1976::kLapseRate[layer]), dh) * R(us1976::kM0) /
         (R(us1976::kRstar) * (t + R(us1976::kLapseRate[layer]) * dh));
}

// The density's series against the formulas: within kSeriesTol of the long-double evaluation everywhere (every
// 0.71 m over the range, the layer bases and the segments' edges, to either side of each by 1 µm and 1 mm), and within
// the round-off of the double evaluation of pow (its relative error grows with the exponent g0 M0/(R* L), 34 in the
// 20-32 km layer: ≈ 4e-15 measured) within kDoubleFormulaTol.
TEST(Us1976, DensitySeriesIsTheFormulaToRoundoff) {
  constexpr double kSeriesTol = 1e-15, kDoubleFormulaTol = 2e-14;
  std::vector<double> zs;
  for (double z = us1976::kMinAltitude; z <= us1976::kMaxAltitude; z += 0.71) zs.push_back(z);
  for (double h = -5250.0; h <= 85000.0; h += 250.0)  // segment edges (geopotential), layer bases among them
    for (double d : {0.0, -1e-6, 1e-6, -1e-3, 1e-3}) zs.push_back(findGeometricAltitude(h) + d);
  zs.push_back(us1976::kMaxAltitude);
  double worst = 0.0, worst_double = 0.0;
  int checked = 0;
  for (double z : zs) {
    if (!(z >= us1976::kMinAltitude && z <= us1976::kMaxAltitude)) continue;
    const double rho = findUs1976Density(z);
    const auto exact = findUs1976DensityByFormula<long double>(z);
    const double e = static_cast<double>(std::abs((static_cast<long double>(rho) - exact) / exact));
    const double ed = relErr(rho, findUs1976DensityByFormula<double>(z));
    worst = std::max(worst, e);
    worst_double = std::max(worst_double, ed);
    if (e > kSeriesTol || ed > kDoubleFormulaTol)
      ADD_FAILURE() << "z = " << z << ": rho " << rho << ", relative error " << e << " (long double), " << ed << " (double)";
    ++checked;
  }
  EXPECT_GT(checked, 120000);
  std::printf(
      "[ measured ] US76 density series: worst relative error %.2e against long double (tol %.0e), %.2e against "
      "the double formula (tol %.0e), %d altitudes\n",
      worst, kSeriesTol, worst_double, kDoubleFormulaTol, checked);
}

// The drag forces' density-only path is the full state's density, to the bit, for every kind and across
// every US76 layer (bases, inside, the ends of the range), and has the same range error.
TEST(Atmosphere, DensityAloneIsTheStatesDensity) {
  for (double z = us1976::kMinAltitude; z <= us1976::kMaxAltitude; z += 137.0)
    ASSERT_EQ(findUs1976Density(z), findUs1976(z).density) << "z = " << z;
  for (double z : {us1976::kMinAltitude, 0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0, us1976::kMaxAltitude})
    EXPECT_EQ(findUs1976Density(z), findUs1976(z).density) << "z = " << z;
  EXPECT_THROW(findUs1976Density(us1976::kMaxAltitude + 1.0), std::out_of_range);
  Atmosphere atm;
  for (Atmosphere::Kind k : {Atmosphere::Kind::Us1976, Atmosphere::Kind::Mars, Atmosphere::Kind::Constant}) {
    atm.kind = k;
    for (double z : {0.0, 1750.0, 30000.0}) EXPECT_EQ(atm.densityAt(z), atm.at(z).density);
  }
}

// ---------------------------------------------------------------------------------------------------
// Gravity
// ---------------------------------------------------------------------------------------------------

TEST(Gravity, UniformIsTheConstantVector) {
  GravityModel g;
  EXPECT_EQ(g.at(Vector3d(1, 2, 3), 1e5), Vector3d(0.0, -9.80665, 0.0));
  g.uniform = Vector3d(0.0, -3.71, 0.0);  // Mars surface gravity, any vector is taken as given
  EXPECT_EQ(g.at(Vector3d::Zero(), 0.0), g.uniform);
}

TEST(Gravity, InverseSquareIsMuOverRSquared) {
  GravityModel g;
  g.kind = GravityModel::Kind::InverseSquare;
  for (double h : {0.0, 1e4, 1e5}) {
    const Vector3d a = g.at(Vector3d(500.0, h, -20.0), h);
    const double r = g.radius + h;
    EXPECT_LE(relErr(a.y(), -g.mu / (r * r)), kSameFormulaTol) << h;
    EXPECT_EQ(a.x(), 0.0);
    EXPECT_EQ(a.z(), 0.0);
  }
  // Inverse square: one radius up, a quarter.
  EXPECT_NEAR(g.at(Vector3d::Zero(), g.radius).y() / g.at(Vector3d::Zero(), 0.0).y(), 0.25, kSameFormulaTol);
}

// NESC case 4 (round non-rotating Earth, r2 = 6371007.1809 m, μ = 3.986004418e14 m³/s²): the initial
// gravitation at 30000 ft, from the formula and from the reference tools' localGravity column (sims 4-6
// agree to 1e-12). The defaults of GravityModel are this case's constants.
TEST(Gravity, NescCase4InitialGravity) {
  GravityModel g;
  g.kind = GravityModel::Kind::InverseSquare;
  const double h = 30000.0 * kFt;
  const double want = 3.986004418e14 / ((6371007.1809 + h) * (6371007.1809 + h));
  EXPECT_NEAR(-g.at(Vector3d(0, h, 0), h).y(), want, kSameFormulaTol * want);
  constexpr double kNescGravityTol = 1e-9;  // the tools print 12 digits and agree to 1e-12
  for (const char* sim : {"04", "05", "06"}) {
    NescRow r;
    ASSERT_NO_FATAL_FAILURE(
        readNescFirstRow(std::string("nesc/Atmos_04_DroppedSphereRoundNonRotation/Atmos_04_sim_") + sim + ".csv", r));
    ASSERT_DOUBLE_EQ(r.altitude_ft, 30000.0);
    const double e = relErr(-g.at(Vector3d(0, h, 0), h).y(), r.gravity_ft_s2 * kFt);
    EXPECT_LE(e, kNescGravityTol) << "sim " << sim;
    std::printf("[ measured ] NESC case 4 sim %s initial gravity: rel. err %.1e (tol %.0e)\n", sim, e, kNescGravityTol);
  }
}

// ---------------------------------------------------------------------------------------------------
// Deterministic wind
// ---------------------------------------------------------------------------------------------------

TEST(Wind, ProfileInterpolatesLinearlyAndHoldsItsEnds) {
  const WindProfile p({{10.0, 2.0, -1.0}, {100.0, 8.0, 0.0}, {500.0, 12.0, 4.0}});
  EXPECT_EQ(p.at(10.0), Vector3d(2.0, 0.0, -1.0));
  EXPECT_EQ(p.at(100.0), Vector3d(8.0, 0.0, 0.0));
  EXPECT_TRUE(test::matricesNear(p.at(55.0), Vector3d(5.0, 0.0, -0.5), kSameFormulaTol));   // halfway
  EXPECT_TRUE(test::matricesNear(p.at(400.0), Vector3d(11.0, 0.0, 3.0), kSameFormulaTol));  // 3/4 of the way
  EXPECT_EQ(p.at(0.0), Vector3d(2.0, 0.0, -1.0));                                           // held below the first row
  EXPECT_EQ(p.at(-50.0), Vector3d(2.0, 0.0, -1.0));
  EXPECT_EQ(p.at(2000.0), Vector3d(12.0, 0.0, 4.0));  // and above the last
  const WindProfile one({{50.0, 3.0, 1.0}});
  EXPECT_EQ(one.at(0.0), Vector3d(3.0, 0.0, 1.0));
  EXPECT_EQ(one.at(1e4), Vector3d(3.0, 0.0, 1.0));
  EXPECT_THAT(
      [] {
        WindProfile bad({{10.0, 0, 0}, {10.0, 1, 0}});
      },
      ThrowsMessage<std::invalid_argument>(HasSubstr("heights must increase strictly; row 1")));
  EXPECT_THROW(WindProfile({}), std::invalid_argument);
}

TEST(Wind, PowerLawShear) {
  const Vector3d v_ref(6.0, 0.0, 8.0);  // 10 m/s at 10 m
  const double alpha = 1.0 / 7.0;       // the classic neutral-stability exponent
  const PowerLawShear s(v_ref, 10.0, alpha);
  EXPECT_TRUE(test::matricesNear(s.at(10.0), v_ref, kSameFormulaTol));
  EXPECT_TRUE(test::matricesNear(s.at(20.0), v_ref * std::pow(2.0, alpha), kSameFormulaTol));
  EXPECT_TRUE(test::matricesNear(s.at(1.25), v_ref * std::pow(0.125, alpha), kSameFormulaTol));
  EXPECT_EQ(s.at(0.0), Vector3d::Zero());
  EXPECT_EQ(s.at(-3.0), Vector3d::Zero());
  EXPECT_THROW(PowerLawShear(v_ref, 0.0, alpha), std::invalid_argument);
  EXPECT_THROW(PowerLawShear(v_ref, 10.0, -0.1), std::invalid_argument);
}

TEST(Wind, OneMinusCosineGustShape) {
  const Vector3d amp(4.0, -2.0, 1.0);
  const OneMinusCosineGust g(3.0, 2.0, amp);
  EXPECT_TRUE(test::matricesNear(g.at(3.0), Vector3d::Zero(), kSameFormulaTol));  // starts at 0
  EXPECT_TRUE(test::matricesNear(g.at(5.0), Vector3d::Zero(), kSameFormulaTol));  // ends at 0
  EXPECT_TRUE(test::matricesNear(g.at(4.0), amp, kSameFormulaTol));               // peak A at the middle
  EXPECT_TRUE(test::matricesNear(g.at(3.5), 0.5 * amp, kSameFormulaTol));         // (A/2)(1 − cos π/2)
  EXPECT_EQ(g.at(2.999), Vector3d::Zero());
  EXPECT_EQ(g.at(5.001), Vector3d::Zero());
  // Symmetric about the middle.
  EXPECT_TRUE(test::matricesNear(g.at(3.3), g.at(4.7), kSameFormulaTol));
  EXPECT_THROW(OneMinusCosineGust(0.0, 0.0, amp), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------------
// Random stream and Dryden turbulence
// ---------------------------------------------------------------------------------------------------

TEST(RandomStream, SplitMix64MatchesTheReferenceAndNormalsAreStandard) {
  // Vigna's splitmix64.c from state 0: the first outputs are quoted with the reference implementation.
  std::uint64_t state = 0;
  EXPECT_EQ(splitMix64(state), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(splitMix64(state), 0x6e789e6aa1b965f4ULL);
  EXPECT_EQ(splitMix64(state), 0x06c45d188009454fULL);

  constexpr int kN = 200000;
  RandomStream a(42), b(42), c(43);
  double sum = 0.0, sum2 = 0.0;
  int diff = 0;
  for (int i = 0; i < kN; ++i) {
    const double x = a.nextNormal();
    EXPECT_EQ(x, b.nextNormal());  // same seed, same stream
    diff += x != c.nextNormal();
    sum += x;
    sum2 += x * x;
  }
  EXPECT_EQ(diff, kN);  // another seed: another stream
  const double mean = sum / kN, var = sum2 / kN - mean * mean;
  // Five standard errors: 1/√n for the mean, √(2/n) for the variance of N(0, 1).
  EXPECT_LE(std::abs(mean), 5.0 / std::sqrt(kN));
  EXPECT_LE(std::abs(var - 1.0), 5.0 * std::sqrt(2.0 / kN));
  RandomStream u(7);
  for (int i = 0; i < 1000; ++i) {
    const double x = u.nextUniform();
    EXPECT_GE(x, 0.0);
    EXPECT_LT(x, 1.0);
  }
}

TEST(Dryden, ScalesFollowMilF8785cLowAltitude) {
  const double w20 = 7.72;  // 15 kt, the spec's "light" turbulence wind at 20 ft [m/s]
  for (double h_ft : {10.0, 100.0, 500.0}) {
    const DrydenScales s = findDrydenScales(h_ft * kFt, w20);
    const double c = 0.177 + 0.000823 * h_ft;
    EXPECT_NEAR(s.length[2], h_ft * kFt, 1e-12);                    // L_w = h
    EXPECT_NEAR(s.length[0], h_ft / std::pow(c, 1.2) * kFt, 1e-9);  // L_u
    EXPECT_EQ(s.length[1], s.length[0]);                            // L_v = L_u
    EXPECT_NEAR(s.sigma[2], 0.1 * w20, 1e-12);                      // σ_w = 0.1 W20
    EXPECT_NEAR(s.sigma[0], 0.1 * w20 / std::pow(c, 0.4), 1e-12);   // σ_u
    EXPECT_EQ(s.sigma[1], s.sigma[0]);
  }
  // At 1000 ft the low-altitude formulas meet the isotropic model (0.177 + 0.823 = 1): L = 1000 ft, σ = σ_w.
  const DrydenScales top = findDrydenScales(1000.0 * kFt, w20);
  EXPECT_TRUE(test::matricesNear(top.length, Vector3d::Constant(1000.0 * kFt), 1e-12));
  EXPECT_TRUE(test::matricesNear(top.sigma, Vector3d::Constant(0.1 * w20), 1e-12));
  EXPECT_TRUE(test::matricesNear(findDrydenScales(1500.0 * kFt, w20).length, Vector3d::Constant(1375.0 * kFt), 1e-9));
  EXPECT_TRUE(test::matricesNear(findDrydenScales(5000.0 * kFt, w20).length, Vector3d::Constant(1750.0 * kFt), 1e-9));
  // Clamped at 10 ft.
  EXPECT_EQ(findDrydenScales(0.0, w20).length, findDrydenScales(10.0 * kFt, w20).length);
  EXPECT_EQ(findDrydenScales(-5.0, w20).sigma, findDrydenScales(10.0 * kFt, w20).sigma);
}

DrydenParameters longSeriesParams() {
  DrydenParameters p;
  p.wind_speed_20ft = 7.72;
  p.airspeed = 10.0;
  p.reference_height = 500.0 * kFt;  // L_u = 1.89 L_w: the components' time constants differ
  p.seed = 0x5eed;
  const Vector3d t = findDrydenScales(p.reference_height, 1.0).length / p.airspeed;
  p.sample_interval = t[0] / 10.0;         // lag T_u is exactly 10 samples
  p.duration = 5.0e5 * p.sample_interval;  // 5e4 T_u
  return p;
}

// Sample autocorrelation of component c at lag m, normalized by the lag-0 sum.
double autocorrelation(const std::vector<Vector3d>& x, int c, std::size_t m) {
  double num = 0.0, den = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    den += x[k][c] * x[k][c];
    if (k + m < x.size()) num += x[k][c] * x[k + m][c];
  }
  return num / den;
}

// Bartlett's large-sample variances for a Gaussian process with autocorrelation rho(lag):
// Var(s²)/σ⁴ ≈ (2/n) Σ_j ρ_j², Var(r_m) ≈ (1/n) Σ_j (ρ_j² + ρ_{j+m} ρ_{j−m} − 4 ρ_m ρ_j ρ_{j−m} + 2 ρ_j² ρ_m²).
template <typename Rho>
std::pair<double, double> bartlett(Rho rho, std::size_t n, int m, int j_max) {
  double s_var = 0.0, s_r = 0.0;
  for (int j = -j_max; j <= j_max; ++j) {
    s_var += rho(j) * rho(j);
    s_r +=
        rho(j) * rho(j) + rho(j + m) * rho(j - m) - 4.0 * rho(m) * rho(j) * rho(j - m) + 2.0 * rho(j) * rho(j) * rho(m) * rho(m);
  }
  const double nd = static_cast<double>(n);
  return {std::sqrt(2.0 * s_var / nd), std::sqrt(s_r / nd)};
}

// The unit-variance series has variance 1 and the Dryden autocorrelations: u at lag T_u is e^(−1),
// v and w at lag T are (1 − 1/2) e^(−1). Bounds are five of Bartlett's standard errors (about 3e-3 for r):
// a time constant wrong by 10% moves ρ(T_u) by 0.035 and fails.
TEST(Dryden, VarianceAndAutocorrelationMatchTheSpectra) {
  constexpr double kSigmas = 5.0;
  const DrydenParameters p = longSeriesParams();
  const DrydenTurbulence turb(p);
  const auto& x = turb.samples();
  const Vector3d t_const = turb.timeConstants();
  const double dt = p.sample_interval;
  for (int c = 0; c < 3; ++c) {
    SCOPED_TRACE("component " + std::to_string(c));
    const double tc = t_const[c];
    const auto rho = [&](int j) {
      const double tau = std::abs(j) * dt / tc;
      return c == 0 ? std::exp(-tau) : (1.0 - 0.5 * tau) * std::exp(-tau);
    };
    const int m = static_cast<int>(std::lround(tc / dt));
    const auto [sd_var, sd_r] = bartlett(rho, x.size(), m, static_cast<int>(60.0 * tc / dt));
    double s2 = 0.0;
    for (const auto& v : x) s2 += v[c] * v[c];
    s2 /= static_cast<double>(x.size());
    const double r = autocorrelation(x, c, static_cast<std::size_t>(m));
    EXPECT_NEAR(s2, 1.0, kSigmas * sd_var);
    EXPECT_NEAR(r, rho(m), kSigmas * sd_r);
    std::printf("[ measured ] Dryden %c: variance %.4f (1 ± %.4f), r(lag %d = %.3f T) = %.4f vs %.4f (± %.4f)\n", "uvw"[c], s2,
                kSigmas * sd_var, m, m * dt / tc, r, rho(m), kSigmas * sd_r);
  }
  // The u check above is at lag 10 samples = L_u/V exactly, where ρ = e^(−1).
  EXPECT_EQ(std::lround(t_const[0] / dt), 10);
  // Independent components: the cross-correlation at lag 0 is within 5/√(n_eff) of 0.
  double uw = 0.0;
  for (const auto& v : x) uw += v[0] * v[2];
  uw /= static_cast<double>(x.size());
  EXPECT_LE(std::abs(uw), kSigmas * std::sqrt(2.0 * t_const[0] / (p.duration)));
}

DrydenParameters shortParams(std::uint64_t seed) {
  DrydenParameters p;
  p.wind_speed_20ft = 7.72;
  p.airspeed = 6.0;
  p.reference_height = 100.0;
  p.sample_interval = 0.02;
  p.duration = 60.0;
  p.seed = seed;
  p.direction = Vector3d(1.0, 0.3, 1.0);  // its Y part is dropped: u along (1, 0, 1)/√2
  return p;
}

TEST(Dryden, SameSeedSameSeriesOtherSeedOtherSeries) {
  const DrydenTurbulence a(shortParams(11)), b(shortParams(11)), c(shortParams(12));
  ASSERT_EQ(a.samples().size(), b.samples().size());
  double max_diff = 0.0;
  for (std::size_t k = 0; k < a.samples().size(); ++k) {
    EXPECT_EQ(a.samples()[k], b.samples()[k]);
    max_diff = std::max(max_diff, (a.samples()[k] - c.samples()[k]).cwiseAbs().maxCoeff());
  }
  EXPECT_GT(max_diff, 1.0);  // unit-variance series from different streams: differences of order 1
}

// Started in the stationary distribution: across many seeds (runs), ν(0) already has variance 1, and
// the lag-one covariance is the spectrum's ρ(dt). Bound: five standard errors, √(2/N) for a mean square
// and √((1 + ρ²)/N) for a mean product of unit normals. A filter started at rest (ν(0) = 0) fails.
TEST(Dryden, StartsInTheStationaryDistribution) {
  constexpr int kRuns = 4000;
  constexpr double kSigmas = 5.0;
  DrydenParameters p = shortParams(0);
  p.duration = 0.0;  // two samples per run
  Vector3d var0 = Vector3d::Zero(), var1 = Vector3d::Zero(), cov01 = Vector3d::Zero();
  Vector3d t_const = Vector3d::Zero();
  for (int i = 0; i < kRuns; ++i) {
    p.seed = 1000 + static_cast<std::uint64_t>(i);
    const DrydenTurbulence turb(p);
    const auto& x = turb.samples();
    var0 += x[0].cwiseProduct(x[0]) / kRuns;
    var1 += x[1].cwiseProduct(x[1]) / kRuns;
    cov01 += x[0].cwiseProduct(x[1]) / kRuns;
    t_const = turb.timeConstants();
  }
  for (int c = 0; c < 3; ++c) {
    const double tau = p.sample_interval / t_const[c];
    const double rho = c == 0 ? std::exp(-tau) : (1.0 - 0.5 * tau) * std::exp(-tau);
    EXPECT_NEAR(var0[c], 1.0, kSigmas * std::sqrt(2.0 / kRuns)) << "component " << c;
    EXPECT_NEAR(var1[c], 1.0, kSigmas * std::sqrt(2.0 / kRuns)) << "component " << c;
    EXPECT_NEAR(cov01[c], rho, kSigmas * std::sqrt((1.0 + rho * rho) / kRuns)) << "component " << c;
  }
  std::printf("[ measured ] Dryden over %d runs: Var nu(0) = (%.3f, %.3f, %.3f) (1 ± %.3f)\n", kRuns, var0[0], var0[1], var0[2],
              kSigmas * std::sqrt(2.0 / kRuns));
}

TEST(Dryden, QueryScalesByIntensityInterpolatesAndIsContinuous) {
  const DrydenParameters p = shortParams(3);
  const DrydenTurbulence turb(p);
  const double h = 40.0;
  const Vector3d sigma = findDrydenScales(h, p.wind_speed_20ft).sigma;
  const Vector3d u_axis = Vector3d(1.0, 0.0, 1.0).normalized(), v_axis = u_axis.cross(Vector3d::UnitY());
  const auto expected = [&](const Vector3d& nu) {
    return Vector3d(sigma[0] * nu[0] * u_axis + sigma[1] * nu[1] * v_axis + sigma[2] * nu[2] * Vector3d::UnitY());
  };
  const auto& x = turb.samples();
  const std::size_t k = 1234;
  const double tk = static_cast<double>(k) * p.sample_interval;
  EXPECT_TRUE(test::matricesNear(turb.at(tk, h), expected(x[k]), kSameFormulaTol));
  EXPECT_TRUE(test::matricesNear(turb.at(tk + 0.5 * p.sample_interval, h), expected(0.5 * (x[k] + x[k + 1])), kSameFormulaTol));
  // Continuous across a sample: the jump over 2e-9 s is the slope times 2e-9.
  const double eps = 1e-9;
  EXPECT_LE((turb.at(tk + eps, h) - turb.at(tk - eps, h)).norm(), 1e-6);
  EXPECT_NO_THROW((void)turb.at(p.duration, h));
  EXPECT_THAT([&] { (void)turb.at(p.duration + 0.5, h); },
              ThrowsMessage<std::out_of_range>(HasSubstr("outside the precomputed series")));
  EXPECT_THROW((void)turb.at(-1e-3, h), std::out_of_range);
  DrydenParameters bad = p;
  bad.airspeed = 0.0;
  EXPECT_THAT([&] { DrydenTurbulence t(bad); }, ThrowsMessage<std::invalid_argument>(HasSubstr("airspeed > 0")));
}

// A WindField is the sum of its parts, and a query is a pure function of (p, t, h): the same values in
// any order, however often asked.
TEST(WindField, SumsItsPartsAndIsIndependentOfQueryOrder) {
  WindField w;
  w.constant = Vector3d(1.0, 0.0, -0.5);
  w.profile = WindProfile({{0.0, 2.0, 0.0}, {300.0, 5.0, 1.0}});
  w.shear = PowerLawShear(Vector3d(3.0, 0.0, 0.0), 10.0, 0.14);
  w.gusts.emplace_back(5.0, 4.0, Vector3d(0.0, 2.0, 3.0));
  w.gusts.emplace_back(20.0, 1.0, Vector3d(-1.0, 0.0, 0.0));
  w.turbulence = DrydenTurbulence(shortParams(99));

  const Vector3d p(10.0, 120.0, -3.0);
  const double t = 7.123, h = p.y();
  const Vector3d parts =
      w.constant + w.profile->at(h) + w.shear->at(h) + w.gusts[0].at(t) + w.gusts[1].at(t) + w.turbulence->at(t, h);
  EXPECT_TRUE(test::matricesNear(w.at(p, t, h), parts, kSameFormulaTol));

  std::vector<double> times;
  for (int i = 0; i <= 600; ++i) times.push_back(0.099 * i + 0.0037 * (i % 7));  // inside [0, 60 s]
  std::vector<double> heights;
  for (std::size_t i = 0; i < times.size(); ++i) heights.push_back(5.0 + 0.5 * static_cast<double>(i));
  std::vector<Vector3d> forward(times.size());
  for (std::size_t i = 0; i < times.size(); ++i) forward[i] = w.at(Vector3d(0, heights[i], 0), times[i], heights[i]);
  std::vector<std::size_t> order(times.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::mt19937 shuffle_rng(2024);
  for (int pass = 0; pass < 3; ++pass) {
    if (pass == 1) std::reverse(order.begin(), order.end());
    if (pass == 2) std::shuffle(order.begin(), order.end(), shuffle_rng);
    for (std::size_t i : order) {
      // Ask several times in a row, as RK4 substeps would: same bits every time.
      for (int rep = 0; rep < 3; ++rep) EXPECT_EQ(w.at(Vector3d(0, heights[i], 0), times[i], heights[i]), forward[i]);
    }
  }
  // A second field built from the same parameters agrees bit for bit.
  WindField w2 = w;
  w2.turbulence = DrydenTurbulence(shortParams(99));
  for (std::size_t i = 0; i < times.size(); i += 37)
    EXPECT_EQ(w2.at(Vector3d(0, heights[i], 0), times[i], heights[i]), forward[i]);
}

}  // namespace

namespace ppsim {
namespace {

// [environment.wind] with every part: the loaded WindField is the sum of the parts built directly.
TEST(WindConfig, ShearGustsAndTurbulenceLoadAsTheirParts) {
  const std::string base = R"(
[simulation]
end_time = 20.0
[environment.wind]
constant = [1.0, 0.0, 0.5]
shear = { wind_at_reference = [6.0, 0.0, 2.0], reference_height = 10.0, exponent = 0.143 }
gust = [ { start = 2.0, duration = 3.0, amplitude = [0.0, 0.0, 4.0] },
         { start = 8.0, duration = 1.0, amplitude = [-2.0, 1.0, 0.0] } ]
turbulence = { wind_speed_20ft = 7.0, airspeed = 30.0, reference_height = 300.0, seed = SEED }
[[virtual_body]]
name = "b"
type = "cartesian"
[[body]]
name = "b"
virtual_body = "b"
mass = 1.0
position = [0.0, 500.0, 0.0]
)";
  auto with = [&](const std::string& seed) {
    std::string s = base;
    s.replace(s.find("SEED"), 4, seed);
    return loadModelString(s, "wind.toml");
  };
  const LoadedModel a = with("42"), b = with("42"), c = with("43");
  const PowerLawShear shear(Vector3d(6.0, 0.0, 2.0), 10.0, 0.143);
  const OneMinusCosineGust g1(2.0, 3.0, Vector3d(0.0, 0.0, 4.0)), g2(8.0, 1.0, Vector3d(-2.0, 1.0, 0.0));
  DrydenParameters dp;
  dp.wind_speed_20ft = 7.0;
  dp.airspeed = 30.0;
  dp.reference_height = 300.0;
  dp.duration = 20.0;
  dp.seed = 42;
  const DrydenTurbulence turb(dp);
  double worst = 0.0, differs = 0.0;
  for (double t = 0.0; t <= 20.0; t += 0.37)
    for (double h : {0.0, 5.0, 50.0, 480.0}) {
      const Vector3d p(0.0, h, 0.0);
      const Vector3d expect = Vector3d(1.0, 0.0, 0.5) + shear.at(h) + g1.at(t) + g2.at(t) + turb.at(t, h);
      worst = std::max(worst, (a.model.wind.at(p, t, h) - expect).norm());
      EXPECT_EQ(a.model.wind.at(p, t, h), b.model.wind.at(p, t, h));  // the same seed: the same air
      differs = std::max(differs, (a.model.wind.at(p, t, h) - c.model.wind.at(p, t, h)).norm());
    }
  EXPECT_LT(worst, 1e-12);
  EXPECT_GT(differs, 0.1);  // another seed: other turbulence
}

}  // namespace
}  // namespace ppsim
