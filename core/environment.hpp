// The environment a parachute-payload system flies through: atmosphere, gravity and wind. Small value
// types and free functions, no dependency on the rest of the core (the parachute physics will call it).
//
// Frames and heights: the global frame has X forward, Y up, Z = X × Y; the ground is the plane Y = 0.
//   altitude [m]: geometric height above the model's datum (Earth: mean sea level / the sphere of
//                 GravityModel::radius; Mars: the Glenn model's zero). altitude = ground_altitude + Y.
//   height   [m]: height above the ground (AGL) = Y in this flat-Earth frame. Wind and turbulence use it.
// Every velocity is in the global frame [m/s]; wind is the velocity of the air (where it blows *to*).
#pragma once
#include <cstdint>
#include <optional>
#include <vector>

#include "core/math.hpp"

namespace ppsim {

// ---------------------------------------------------------------------------------------------------
// Atmosphere
// ---------------------------------------------------------------------------------------------------

struct AtmosphereState {
  double temperature = 0.0;     // kinetic temperature [K]
  double pressure = 0.0;        // [Pa]
  double density = 0.0;         // [kg/m^3]
  double speed_of_sound = 0.0;  // [m/s]
};

// U.S. Standard Atmosphere 1976 (NOAA-S/T 76-1562, NASA-TM-X-74335), the defining constants of its
// Tables 2 and 4 and Eqs. (18), (23), (33a/b), (42), (50). Everything below is computed from these.
namespace us1976 {
inline constexpr double kR0 = 6356766.0;         // Earth radius for geopotential altitude, Eq. (18) [m]
inline constexpr double kG0 = 9.80665;           // standard gravity [m/s^2] (g0' = 9.80665 m²/(s² m'))
inline constexpr double kM0 = 28.9644;           // sea-level mean molecular weight [kg/kmol]
inline constexpr double kRstar = 8314.32;        // gas constant of the standard [J/(kmol K)]
inline constexpr double kGamma = 1.4;            // ratio of specific heats
inline constexpr double kT0 = 288.15;            // sea-level temperature [K]
inline constexpr double kP0 = 101325.0;          // sea-level pressure [Pa]
inline constexpr double kMinAltitude = -5000.0;  // geometric, the first layer extrapolated below 0 [m]
inline constexpr double kMaxAltitude = 86000.0;  // geometric; 84852 m geopotential [m]
inline constexpr int kLayers = 7;
// Table 4: layer bases H_b (geopotential) [m] and molecular-scale temperature gradients L_M,b [K/m].
inline constexpr double kLayerBase[kLayers + 1] = {0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0, 84852.0};
inline constexpr double kLapseRate[kLayers] = {-0.0065, 0.0, 0.001, 0.0028, 0.0, -0.0028, -0.002};
}  // namespace us1976

// Eq. (18): geopotential altitude H = r0 z / (r0 + z) [m'] of the geometric altitude z [m], and back.
double findGeopotentialAltitude(double altitude);
double findGeometricAltitude(double geopotential);

// US 1976 at the geometric altitude [m] in [−5 km, 86 km] (below 0 the first layer is extrapolated, as
// the standard's own tables do down to −5 km). Molecular-scale temperature T_M is linear in H per layer
// (Eq. 23); pressure is the hydrostatic solution (Eq. 33a gradient layers, 33b isothermal), chained from
// P0, so no base pressure is typed in; ρ = P M0 / (R* T_M) (Eq. 42), evaluated as the Taylor series of these formulas
// on 250 m geopotential segments (within a few units of the last place of their exact value, core/environment.cpp);
// a = √(γ R* T_M / M0) (Eq. 50).
// Kinetic temperature T = T_M · M/M0, with M/M0 from Table 8 (1 at 80 km, 0.999579 at 86 km, 0.5 km
// steps, interpolated linearly); below 80 km M = M0 and T = T_M. The correction only changes T (by at
// most 4.2e-4 relative, at 86 km); p, ρ and a depend on T_M alone. Throws std::out_of_range outside
// the range, naming the altitude and the range.
AtmosphereState findUs1976(double altitude);
// Its density alone [kg/m^3], the same number as findUs1976(altitude).density without the pressure, temperature and
// speed of sound (the drag forces' only need, on every evaluation): no pow.
double findUs1976Density(double altitude);

// Mars, the NASA Glenn Research Center "Mars Atmosphere Model - Metric Units"
// (grc.nasa.gov/www/k-12/airplane/atmosmrm.html; curve fits to Mars Global Surveyor measurements):
//   h < 7000 m:  T = −31 − 0.000998 h [°C];   h ≥ 7000 m: T = −23.4 − 0.00222 h [°C]
//   p = 0.699 exp(−0.00009 h) [kPa];  ρ = p / (0.1921 (T + 273.1)) [kg/m^3]
// h is the altitude [m] above the model's zero. T [K] = T[°C] + 273.15; ρ is the page's formula as
// printed (its 273.1 makes ρ differ from p/(R T) by 2e-4). The fit is crude: T jumps by 0.95 K at 7 km,
// and it is a global mean (no season, latitude or dust). Speed of sound a = √(γ R T) with R = 192.1
// J/(kg K) (the page's 0.1921 kJ/(kg K)) and γ = 1.29 (CO2-dominated gas near 200 K; not from the page).
// Throws std::out_of_range outside [−10 km, 80 km] (the fit's T reaches 0 K at 112 km).
namespace mars_glenn {
inline constexpr double kGasConstant = 192.1;  // [J/(kg K)]
inline constexpr double kGamma = 1.29;
inline constexpr double kMinAltitude = -10000.0;  // [m]
inline constexpr double kMaxAltitude = 80000.0;   // [m]
}  // namespace mars_glenn
AtmosphereState findMarsGlenn(double altitude);

struct Atmosphere {
  enum class Kind { Us1976, Mars, Constant };
  Kind kind = Kind::Us1976;
  AtmosphereState constant{us1976::kT0, us1976::kP0, 1.225, 340.294};  // Kind::Constant (US76 sea level)
  double ground_altitude = 0.0;  // altitude of the ground (Y = 0) above the model's datum [m]

  // The state at `altitude` [m above the datum]. Throws std::out_of_range outside the model's range.
  AtmosphereState at(double altitude) const;
  // at(altitude).density, computed alone.
  double densityAt(double altitude) const;
  // altitude = ground_altitude + y, y = height above the ground (global Y) [m].
  double findAltitude(double y) const { return ground_altitude + y; }
};

// ---------------------------------------------------------------------------------------------------
// Gravity
// ---------------------------------------------------------------------------------------------------

// Uniform: the constant vector `uniform` [m/s^2, global]. InverseSquare: |g| = μ / (radius + altitude)²
// along −Y, the NESC check cases' spherical, non-rotating Earth (NASA/TM-2015-218675 Vol. II Table 73:
// μ = 3.986004418e14 m³/s², r2 = 6371007.1809 m). Flat-Earth approximation: the direction stays −Y
// however far the body drifts (the true local vertical turns by x/R rad, 1.6e-4 rad per km of drift),
// and the magnitude uses the altitude only, not the horizontal offset. No centrifugal term.
struct GravityModel {
  enum class Kind { Uniform, InverseSquare };
  Kind kind = Kind::Uniform;
  Vector3d uniform{0.0, -us1976::kG0, 0.0};  // [m/s^2]
  double mu = 3.986004418e14;                // [m^3/s^2]
  double radius = 6371007.1809;              // [m]

  // Gravitational acceleration [m/s^2, global] at p_global [m] and `altitude` [m above the sphere].
  Vector3d at(const Vector3d& p_global, double altitude) const;
};

// ---------------------------------------------------------------------------------------------------
// Random numbers: the only noise source of the environment, reproducible from a 64-bit seed.
// ---------------------------------------------------------------------------------------------------

// SplitMix64 (Steele, Lea, Flood 2014; Vigna's reference splitmix64.c): advances `state`, returns the next.
std::uint64_t splitMix64(std::uint64_t& state);

// xoshiro256** 1.0 (Blackman & Vigna 2018), state filled from the seed by splitMix64 as its authors
// recommend; normals by the Box–Muller transform (both values used, in order). Same seed → same stream:
// the integers are identical everywhere; the normals go through std::log/sin/cos, so another C library
// may differ in the last bit.
class RandomStream {
 public:
  explicit RandomStream(std::uint64_t seed);
  std::uint64_t nextU64();
  double nextUniform();  // in [0, 1), 53 random bits
  double nextNormal();   // standard normal N(0, 1)

 private:
  std::uint64_t s_[4];
  double spare_ = 0.0;
  bool has_spare_ = false;
};

// ---------------------------------------------------------------------------------------------------
// Wind
// ---------------------------------------------------------------------------------------------------

// Horizontal wind against height above the ground, from a table: linear interpolation between rows,
// the end rows' values held beyond the ends. Heights strictly increasing (else std::invalid_argument).
struct WindProfileRow {
  double height = 0.0;  // [m AGL]
  double vx = 0.0;      // [m/s] along global X
  double vz = 0.0;      // [m/s] along global Z
};
class WindProfile {
 public:
  explicit WindProfile(std::vector<WindProfileRow> rows);
  Vector3d at(double height) const;  // (vx, 0, vz) [m/s]
  // dw/dh [1/s]: the slope of the segment holding `height` (of the one above at a row), 0 beyond the ends.
  Vector3d slope(double height) const;
  const std::vector<WindProfileRow>& rows() const { return rows_; }

 private:
  std::vector<WindProfileRow> rows_;
};

// Power-law shear: v(h) = v_ref (h / h_ref)^α for h > 0, 0 at and below the ground. v_ref is the wind
// vector at the reference height (its direction is kept). Needs h_ref > 0, α ≥ 0 (std::invalid_argument).
class PowerLawShear {
 public:
  PowerLawShear(const Vector3d& v_ref, double h_ref, double alpha);
  Vector3d at(double height) const;
  // dw/dh = v_ref α (h/h_ref)^(α−1) / h_ref [1/s] for h > 0 (unbounded at the ground for α < 1), 0 at and below it.
  Vector3d slope(double height) const;

 private:
  Vector3d v_ref_;
  double h_ref_, alpha_;
};

// Discrete 1 − cos gust (the MIL-F-8785C §3.7 discrete-gust shape):
// v = (A/2)(1 − cos(2π (t − t0)/T)) for t0 ≤ t ≤ t0 + T, 0 outside; its peak A is at the middle.
// A gust of length d crossed at speed V has T = d/V. Needs duration > 0 (std::invalid_argument).
class OneMinusCosineGust {
 public:
  OneMinusCosineGust(double start, double duration, const Vector3d& amplitude);
  Vector3d at(double t) const;
  // dw/dt = (π A / T) sin(2π (t − t0)/T) inside the gust, 0 outside [m/s^2].
  Vector3d rate(double t) const;
  double start() const { return start_; }            // [s]
  double end() const { return start_ + duration_; }  // [s]

 private:
  double start_, duration_;
  Vector3d amplitude_;
};

// Dryden turbulence, MIL-F-8785C (1980) §3.7: the Dryden form with the low-altitude scale lengths and
// intensities (the same in MIL-HDBK-1797). Heights in ft inside the formulas:
//   h ≤ 1000 ft: L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2,
//                σ_w = 0.1 W20, σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4
//   h is clamped below at 10 ft (the lower edge of the model);
//   1000–2000 ft: L interpolated linearly to the medium/high-altitude 1750 ft; above 2000 ft L = 1750 ft;
//   σ = 0.1 W20 above 1000 ft (this module does not model the high-altitude exceedance-probability
//   intensities; state them through W20 if needed).
// W20 is the mean wind speed at 20 ft (6.096 m).
struct DrydenScales {
  Vector3d length;  // (L_u, L_v, L_w) [m]
  Vector3d sigma;   // (σ_u, σ_v, σ_w) [m/s]
};
DrydenScales findDrydenScales(double height, double wind_speed_20ft);

struct DrydenParameters {
  double wind_speed_20ft = 0.0;            // W20 [m/s], >= 0
  double airspeed = 0.0;                   // V [m/s], > 0: turns the frozen spatial field into time (Taylor), e.g.
                                           // the descent rate
  double reference_height = 0.0;           // [m AGL] whose scale lengths set the filters' time constants L/V
  double sample_interval = 0.01;           // dt [s], > 0; should be well below the smallest L/V
  double duration = 0.0;                   // t_end [s], >= 0: the series covers [0, t_end]
  std::uint64_t seed = 0;                  // the run's stream
  Vector3d direction = Vector3d::UnitX();  // u axis: the horizontal mean-wind direction (Y part dropped)
};

// Components: u along `direction`, v = u × Y (horizontal, to the right of u; +Z for u = X), w along +Y
// (the military specs' w is positive down; the process is symmetric, so only the axis matters).
// The filters are exact discretizations (sampled at dt) of the Dryden shaping filters with time constant
// T = L/V at the reference height: u is first order, autocorrelation σ² e^(−τ/T); v and w are second order,
// σ² (1 − τ/(2T)) e^(−τ/T), all driven by unit white noise from RandomStream(seed) and started in the
// stationary distribution. The unit-variance series is computed once, at construction, over [0, t_end];
// between samples it is interpolated linearly, so a query is a pure function of t: RK4 substeps see a
// continuous signal and the result does not depend on how often or in what order the wind is asked for.
// The intensities σ(h) are evaluated at the query height (the time constants are not: a filter whose time
// constant changed along the trajectory could not be precomputed). Linear interpolation lowers the
// variance between samples by at most (1 − ρ(dt))/2. Memory: 24 bytes per sample (at most 1e7 samples).
class DrydenTurbulence {
 public:
  explicit DrydenTurbulence(const DrydenParameters& params);  // std::invalid_argument on bad parameters

  // Turbulent velocity [m/s, global] at time t [s] in [0, t_end] (else std::out_of_range) and height [m AGL].
  Vector3d at(double t, double height) const;
  // Its rate along a path at `height` climbing at vy [m/s]: the central difference
  // (w(t + δ, h + vy δ) − w(t − δ, h − vy δ)) / 2δ with δ = dt/2 (one-sided within δ of the series' ends). The
  // series is linear between samples, so this is its exact slope except within δ of a sample, where it blends
  // the two neighbouring slopes linearly: a rate continuous in t (an integrator does not see it jump at the
  // samples), that of the interpolant to O(dt) there [m/s^2].
  Vector3d rateAlong(double t, double height, double vy) const;

  // The unit-variance (u, v, w) series at t = k dt, k = 0 … n−1 (n dt ≥ t_end + dt).
  const std::vector<Vector3d>& samples() const { return samples_; }
  const DrydenParameters& params() const { return params_; }
  // Filter time constants T = L/V at the reference height, (u, v, w) [s].
  const Vector3d& timeConstants() const { return time_constants_; }

 private:
  DrydenParameters params_;
  Vector3d time_constants_;
  Vector3d axis_u_, axis_v_;
  std::vector<Vector3d> samples_;
};

// The sum of every part that is present. The query is const, allocation-free and deterministic.
struct WindField {
  Vector3d constant = Vector3d::Zero();  // [m/s]
  std::optional<WindProfile> profile;
  std::optional<PowerLawShear> shear;
  std::vector<OneMinusCosineGust> gusts;
  std::optional<DrydenTurbulence> turbulence;

  // Air velocity [m/s, global] at p_global [m], time t [s], height [m AGL] (= p_global.y() on flat Earth;
  // p_global is for spatially varying fields and unused by the present parts).
  Vector3d at(const Vector3d& p_global, double t, double height) const;
  // The wind's rate along a path through p_global with velocity v [m/s] at time t: d/dt w(p(t), t) =
  // ∂w/∂t + (∇w) v [m/s^2, global]. Analytic for the profile and shear (their slope times v_y, the rate of
  // the height) and for the gusts; the turbulence's central difference (DrydenTurbulence::rateAlong).
  Vector3d rateAlong(const Vector3d& p_global, const Vector3d& v, double t, double height) const;
};

}  // namespace ppsim
