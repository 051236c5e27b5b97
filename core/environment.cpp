#include "core/environment.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace ppsim {

namespace {

std::string formatRangeError(const char* model, double altitude, double lo, double hi) {
  std::ostringstream s;
  s << model << ": altitude " << altitude << " m is outside the model's range [" << lo << " m, " << hi << " m]";
  return s.str();
}

// Base molecular-scale temperature and pressure of each US76 layer, chained from (T0, P0) by the same
// formulas as inside a layer (Eqs. 23, 33a, 33b).
struct Us1976Bases {
  std::array<double, us1976::kLayers> temperature;
  std::array<double, us1976::kLayers> pressure;
};

// g0 M0 / R* [K/m]: the hydrostatic constant of Eqs. (33a), (33b).
constexpr double kHydrostatic = us1976::kG0 * us1976::kM0 / us1976::kRstar;

double us1976LayerPressure(double p_b, double t_b, double lapse, double dh) {
  if (lapse == 0.0) return p_b * std::exp(-kHydrostatic * dh / t_b);      // Eq. (33b)
  return p_b * std::pow(t_b / (t_b + lapse * dh), kHydrostatic / lapse);  // Eq. (33a)
}

const Us1976Bases& us1976Bases() {
  static const Us1976Bases bases = [] {
    Us1976Bases b{};
    b.temperature[0] = us1976::kT0;
    b.pressure[0] = us1976::kP0;
    for (int i = 1; i < us1976::kLayers; ++i) {
      const double dh = us1976::kLayerBase[i] - us1976::kLayerBase[i - 1];
      b.temperature[i] = b.temperature[i - 1] + us1976::kLapseRate[i - 1] * dh;
      b.pressure[i] = us1976LayerPressure(b.pressure[i - 1], b.temperature[i - 1], us1976::kLapseRate[i - 1], dh);
    }
    return b;
  }();
  return bases;
}

// Table 8: M/M0 at geometric altitudes 80.0, 80.5, …, 86.0 km.
constexpr double kMolecularWeightRatioStart = 80000.0;  // [m]
constexpr double kMolecularWeightRatioStep = 500.0;     // [m]
constexpr std::array<double, 13> kMolecularWeightRatio = {1.000000, 0.999996, 0.999989, 0.999971, 0.999941, 0.999909, 0.999870,
                                                          0.999829, 0.999786, 0.999741, 0.999694, 0.999641, 0.999579};

double findMolecularWeightRatio(double altitude) {
  if (altitude <= kMolecularWeightRatioStart) return 1.0;
  const double s = (altitude - kMolecularWeightRatioStart) / kMolecularWeightRatioStep;
  const auto last = static_cast<double>(kMolecularWeightRatio.size() - 1);
  if (s >= last) return kMolecularWeightRatio.back();
  const auto k = static_cast<std::size_t>(s);
  const double f = s - static_cast<double>(k);
  return (1.0 - f) * kMolecularWeightRatio[k] + f * kMolecularWeightRatio[k + 1];
}

constexpr double kFoot = 0.3048;  // [m], exact

// P(n+1, x) = 1 − e^(−x) Σ_{k≤n} x^k/k! (regularized lower incomplete gamma, integer order), without
// the cancellation of the closed form at small x: the series of positive terms e^(−x) Σ_{k>n} x^k/k!.
double lowerGammaRegularized(int n, double x) {
  if (x > 1.0) {
    double sum = 0.0, term = 1.0;
    for (int k = 0; k <= n; ++k) {
      if (k > 0) term *= x / k;
      sum += term;
    }
    return 1.0 - std::exp(-x) * sum;
  }
  double term = 1.0;
  for (int k = 1; k <= n + 1; ++k) term *= x / k;  // x^(n+1)/(n+1)!
  double sum = 0.0;
  for (int k = n + 2; k < n + 40 && term > 1e-18 * sum; ++k) {
    sum += term;
    term *= x / k;
  }
  return std::exp(-x) * sum;
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// Atmosphere
// ---------------------------------------------------------------------------------------------------

double findGeopotentialAltitude(double altitude) { return us1976::kR0 * altitude / (us1976::kR0 + altitude); }
double findGeometricAltitude(double geopotential) { return us1976::kR0 * geopotential / (us1976::kR0 - geopotential); }

namespace {

// Molecular-scale temperature T_M [K] and pressure [Pa] at a geometric altitude (Eqs. 23, 33a, 33b).
struct Us1976Point {
  double t_m, pressure;
};

Us1976Point findUs1976Point(double altitude) {
  if (!(altitude >= us1976::kMinAltitude && altitude <= us1976::kMaxAltitude))
    throw std::out_of_range(
        formatRangeError("US Standard Atmosphere 1976", altitude, us1976::kMinAltitude, us1976::kMaxAltitude));
  const double h = findGeopotentialAltitude(altitude);
  int layer = 0;
  while (layer + 1 < us1976::kLayers && h >= us1976::kLayerBase[layer + 1]) ++layer;
  const Us1976Bases& b = us1976Bases();
  const double dh = h - us1976::kLayerBase[layer];
  const double lapse = us1976::kLapseRate[layer];
  return {b.temperature[layer] + lapse * dh, us1976LayerPressure(b.pressure[layer], b.temperature[layer], lapse, dh)};
}

// The density on geopotential segments of kDensitySegment, none across a layer base (the bases are multiples of
// it), as the Taylor series about each segment's midpoint H_m to s^kDensityDegree. With T_m = T(H_m), ρ_m = ρ(H_m):
//   gradient layer (Eqs. 23, 33a, 42): ρ(H_m + s) = ρ_m (1 + a s)^e,   a = L/T_m, e = −g0 M0/(R* L) − 1;
//   isothermal layer (Eqs. 33b, 42):   ρ(H_m + s) = ρ_m exp(−b s),     b = g0 M0/(R* T_b).
// Term k is ρ_m C(e, k) (a s)^k or ρ_m (−b s)^k/k!; with |s| ≤ 125 m, |e a s| and |b s| ≤ 0.023 (T ≥ 186.87 K),
// so the first omitted term is below 3e-18 ρ. The coefficients come from the same formulas in long double (the
// base temperatures and pressures chained again), so ρ is within a few units of the last place of the exact
// formulas, rather than of the double evaluation of pow, whose round-off grows with the exponent (≈ 4e-15 in the
// 20-32 km layer). tests/core/test_environment.cpp holds it to both.
constexpr double kDensitySegment = 250.0;  // [m'] geopotential
constexpr int kDensityDegree = 7;
constexpr double kDensityStart = -5250.0;  // [m'], below H(−5 km) = −5003.9 m', a multiple of the segment
using DensityCoefficients = std::array<double, kDensityDegree + 1>;
// Segments to H(86 km) = 84852.05 m' (Eq. 18): 361. A fixed array: the first density evaluation, which builds the
// table, allocates nothing (a run's hot loop does not allocate).
constexpr double kDensityTop = us1976::kR0 * us1976::kMaxAltitude / (us1976::kR0 + us1976::kMaxAltitude);
constexpr auto kDensitySegments = static_cast<std::size_t>((kDensityTop - kDensityStart) / kDensitySegment) + 1;

struct Us1976DensityTable {
  std::array<DensityCoefficients, kDensitySegments> segments{};
  Us1976DensityTable() {
    using L = long double;
    const L g0m0_r = static_cast<L>(us1976::kG0) * static_cast<L>(us1976::kM0) / static_cast<L>(us1976::kRstar);
    std::array<L, us1976::kLayers> t_b{}, p_b{};
    const auto pressure = [&](L p0, L t0, L lapse, L dh) {  // Eqs. (33a), (33b)
      return lapse == 0 ? p0 * std::exp(-g0m0_r * dh / t0) : p0 * std::pow(t0 / (t0 + lapse * dh), g0m0_r / lapse);
    };
    t_b[0] = us1976::kT0;
    p_b[0] = us1976::kP0;
    for (int i = 1; i < us1976::kLayers; ++i) {
      const L dh = static_cast<L>(us1976::kLayerBase[i]) - static_cast<L>(us1976::kLayerBase[i - 1]);
      t_b[i] = t_b[i - 1] + static_cast<L>(us1976::kLapseRate[i - 1]) * dh;
      p_b[i] = pressure(p_b[i - 1], t_b[i - 1], us1976::kLapseRate[i - 1], dh);
    }
    for (std::size_t j = 0; j < kDensitySegments; ++j) {
      const L mid = kDensityStart + (static_cast<L>(j) + 0.5L) * kDensitySegment;
      int layer = 0;
      while (layer + 1 < us1976::kLayers && mid >= us1976::kLayerBase[layer + 1]) ++layer;
      const L lapse = us1976::kLapseRate[layer], dh = mid - static_cast<L>(us1976::kLayerBase[layer]);
      const L t_m = t_b[layer] + lapse * dh;
      const L rho_m = pressure(p_b[layer], t_b[layer], lapse, dh) * static_cast<L>(us1976::kM0) /
                      (static_cast<L>(us1976::kRstar) * t_m);  // Eq. (42)
      L term = rho_m;                                          // ρ_m C(e, k) a^k, or ρ_m (−b)^k/k!
      for (int k = 0; k <= kDensityDegree; ++k) {
        segments[j][static_cast<std::size_t>(k)] = static_cast<double>(term);
        if (lapse == 0)
          term *= -g0m0_r / t_m / (k + 1);
        else
          term *= (-g0m0_r / lapse - 1 - k) / (k + 1) * (lapse / t_m);
      }
    }
  }
};

double findUs1976TableDensity(double altitude) {
  if (!(altitude >= us1976::kMinAltitude && altitude <= us1976::kMaxAltitude))
    throw std::out_of_range(
        formatRangeError("US Standard Atmosphere 1976", altitude, us1976::kMinAltitude, us1976::kMaxAltitude));
  static const Us1976DensityTable table;
  const double h = findGeopotentialAltitude(altitude);
  const double x = (h - kDensityStart) * (1.0 / kDensitySegment);
  // Within the range x ∈ [0.98, 360.41] (H from −5003.9 m' to 84852.05 m'); a product that rounds across a segment's
  // edge takes the neighbour's series a hair beyond its end, where it is as exact (at a layer base the two layers' ρ agree).
  const auto j = std::min(static_cast<std::size_t>(x), table.segments.size() - 1);
  const double s = h - (kDensityStart + (static_cast<double>(j) + 0.5) * kDensitySegment);
  const DensityCoefficients& c = table.segments[j];
  static_assert(kDensityDegree == 7, "Estrin's scheme below is written for degree 7");
  const double s2 = s * s;  // Estrin's scheme: the terms in pairs, a shorter chain of dependent operations than Horner's
  const double lo = (c[0] + c[1] * s) + (c[2] + c[3] * s) * s2, hi = (c[4] + c[5] * s) + (c[6] + c[7] * s) * s2;
  return lo + hi * (s2 * s2);
}

}  // namespace

AtmosphereState findUs1976(double altitude) {
  const Us1976Point p = findUs1976Point(altitude);
  AtmosphereState s;
  s.pressure = p.pressure;
  s.density = findUs1976TableDensity(altitude);  // Eq. (42) to round-off, without a pow (above)
  s.speed_of_sound = std::sqrt(us1976::kGamma * us1976::kRstar * p.t_m / us1976::kM0);  // Eq. (50)
  s.temperature = p.t_m * findMolecularWeightRatio(altitude);                           // T = T_M M/M0
  return s;
}

double findUs1976Density(double altitude) { return findUs1976TableDensity(altitude); }

AtmosphereState findMarsGlenn(double altitude) {
  if (!(altitude >= mars_glenn::kMinAltitude && altitude <= mars_glenn::kMaxAltitude))
    throw std::out_of_range(
        formatRangeError("Mars (NASA Glenn model)", altitude, mars_glenn::kMinAltitude, mars_glenn::kMaxAltitude));
  const double t_c = altitude < 7000.0 ? -31.0 - 0.000998 * altitude : -23.4 - 0.00222 * altitude;
  const double p_kpa = 0.699 * std::exp(-0.00009 * altitude);
  AtmosphereState s;
  s.temperature = t_c + 273.15;
  s.pressure = 1000.0 * p_kpa;
  s.density = p_kpa / (0.1921 * (t_c + 273.1));
  s.speed_of_sound = std::sqrt(mars_glenn::kGamma * mars_glenn::kGasConstant * s.temperature);
  return s;
}

double Atmosphere::densityAt(double altitude) const {
  switch (kind) {
    case Kind::Us1976:
      return findUs1976Density(altitude);
    case Kind::Mars:
      return findMarsGlenn(altitude).density;
    case Kind::Constant:
      return constant.density;
  }
  return constant.density;
}

AtmosphereState Atmosphere::at(double altitude) const {
  switch (kind) {
    case Kind::Us1976:
      return findUs1976(altitude);
    case Kind::Mars:
      return findMarsGlenn(altitude);
    case Kind::Constant:
      return constant;
  }
  return constant;
}

// ---------------------------------------------------------------------------------------------------
// Gravity
// ---------------------------------------------------------------------------------------------------

Vector3d GravityModel::at(const Vector3d& /*p_global*/, double altitude) const {
  switch (kind) {
    case Kind::Uniform:
      return uniform;
    case Kind::InverseSquare: {
      const double r = radius + altitude;
      return Vector3d(0.0, -mu / (r * r), 0.0);
    }
  }
  return uniform;
}

// ---------------------------------------------------------------------------------------------------
// Random numbers
// ---------------------------------------------------------------------------------------------------

std::uint64_t splitMix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

RandomStream::RandomStream(std::uint64_t seed) {
  for (auto& s : s_) s = splitMix64(seed);
}

std::uint64_t RandomStream::nextU64() {
  const auto rotl = [](std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); };
  const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double RandomStream::nextUniform() { return static_cast<double>(nextU64() >> 11) * 0x1.0p-53; }

double RandomStream::nextNormal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double u1 = 1.0 - nextUniform();  // (0, 1]: log is finite
  const double u2 = nextUniform();
  const double r = std::sqrt(-2.0 * std::log(u1));
  const double a = 2.0 * std::numbers::pi * u2;
  spare_ = r * std::sin(a);
  has_spare_ = true;
  return r * std::cos(a);
}

// ---------------------------------------------------------------------------------------------------
// Wind
// ---------------------------------------------------------------------------------------------------

WindProfile::WindProfile(std::vector<WindProfileRow> rows) : rows_(std::move(rows)) {
  if (rows_.empty()) throw std::invalid_argument("wind profile: expected at least one row, found none");
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    const auto& r = rows_[i];
    if (!std::isfinite(r.height) || !std::isfinite(r.vx) || !std::isfinite(r.vz))
      throw std::invalid_argument("wind profile: row " + std::to_string(i) + " has a non-finite entry");
    if (i > 0 && !(r.height > rows_[i - 1].height)) {
      std::ostringstream s;
      s << "wind profile: heights must increase strictly; row " << i << " has height " << r.height << " m after "
        << rows_[i - 1].height << " m";
      throw std::invalid_argument(s.str());
    }
  }
}

Vector3d WindProfile::at(double height) const {
  if (height <= rows_.front().height) return Vector3d(rows_.front().vx, 0.0, rows_.front().vz);
  if (height >= rows_.back().height) return Vector3d(rows_.back().vx, 0.0, rows_.back().vz);
  const auto hi =
      std::upper_bound(rows_.begin(), rows_.end(), height, [](double h, const WindProfileRow& r) { return h < r.height; });
  const auto lo = hi - 1;
  const double f = (height - lo->height) / (hi->height - lo->height);
  return Vector3d((1.0 - f) * lo->vx + f * hi->vx, 0.0, (1.0 - f) * lo->vz + f * hi->vz);
}

Vector3d WindProfile::slope(double height) const {
  if (height < rows_.front().height || height >= rows_.back().height) return Vector3d::Zero();
  const auto hi =
      std::upper_bound(rows_.begin(), rows_.end(), height, [](double h, const WindProfileRow& r) { return h < r.height; });
  const auto lo = hi - 1;
  const double dh = hi->height - lo->height;
  return Vector3d((hi->vx - lo->vx) / dh, 0.0, (hi->vz - lo->vz) / dh);
}

PowerLawShear::PowerLawShear(const Vector3d& v_ref, double h_ref, double alpha) : v_ref_(v_ref), h_ref_(h_ref), alpha_(alpha) {
  if (!(h_ref > 0.0) || !std::isfinite(h_ref))
    throw std::invalid_argument("power-law shear: expected a reference height > 0 m, found " + std::to_string(h_ref));
  if (!(alpha >= 0.0) || !std::isfinite(alpha))
    throw std::invalid_argument("power-law shear: expected an exponent >= 0, found " + std::to_string(alpha));
  if (!v_ref.allFinite()) throw std::invalid_argument("power-law shear: the reference wind is not finite");
}

Vector3d PowerLawShear::at(double height) const {
  if (height <= 0.0) return Vector3d::Zero();
  return v_ref_ * std::pow(height / h_ref_, alpha_);  // v = v_ref (h/h_ref)^α
}

Vector3d PowerLawShear::slope(double height) const {
  if (height <= 0.0 || alpha_ == 0.0) return Vector3d::Zero();
  return v_ref_ * (alpha_ * std::pow(height / h_ref_, alpha_ - 1.0) / h_ref_);  // dv/dh = v_ref α (h/h_ref)^(α−1)/h_ref
}

OneMinusCosineGust::OneMinusCosineGust(double start, double duration, const Vector3d& amplitude)
    : start_(start), duration_(duration), amplitude_(amplitude) {
  if (!(duration > 0.0) || !std::isfinite(duration))
    throw std::invalid_argument("1-cos gust: expected a duration > 0 s, found " + std::to_string(duration));
  if (!std::isfinite(start) || !amplitude.allFinite())
    throw std::invalid_argument("1-cos gust: start time and amplitude must be finite");
}

Vector3d OneMinusCosineGust::at(double t) const {
  const double s = (t - start_) / duration_;
  if (s < 0.0 || s > 1.0) return Vector3d::Zero();
  return 0.5 * (1.0 - std::cos(2.0 * std::numbers::pi * s)) * amplitude_;  // (A/2)(1 − cos 2π(t − t0)/T)
}

Vector3d OneMinusCosineGust::rate(double t) const {
  const double s = (t - start_) / duration_;
  if (s < 0.0 || s > 1.0) return Vector3d::Zero();
  return (std::numbers::pi / duration_) * std::sin(2.0 * std::numbers::pi * s) * amplitude_;  // (π A/T) sin 2π(t − t0)/T
}

DrydenScales findDrydenScales(double height, double wind_speed_20ft) {
  constexpr double kLowTop = 1000.0, kMediumTop = 2000.0, kHighLength = 1750.0, kFloor = 10.0;  // [ft]
  const double h = std::max(height / kFoot, kFloor);
  const double sigma_w = 0.1 * wind_speed_20ft;
  DrydenScales s;
  if (h <= kLowTop) {
    const double c = 0.177 + 0.000823 * h;
    const double l_uv = h / std::pow(c, 1.2);
    s.length = Vector3d(l_uv, l_uv, h) * kFoot;
    const double sigma_uv = sigma_w / std::pow(c, 0.4);
    s.sigma = Vector3d(sigma_uv, sigma_uv, sigma_w);
    return s;
  }
  const double f = std::min((h - kLowTop) / (kMediumTop - kLowTop), 1.0);
  const double l = (1.0 - f) * kLowTop + f * kHighLength;
  s.length = Vector3d::Constant(l * kFoot);
  s.sigma = Vector3d::Constant(sigma_w);
  return s;
}

DrydenTurbulence::DrydenTurbulence(const DrydenParameters& params) : params_(params) {
  const auto fail = [](const std::string& what) { throw std::invalid_argument("Dryden turbulence: " + what); };
  if (!(params.wind_speed_20ft >= 0.0) || !std::isfinite(params.wind_speed_20ft))
    fail("expected a wind speed at 20 ft >= 0 m/s, found " + std::to_string(params.wind_speed_20ft));
  if (!(params.airspeed > 0.0) || !std::isfinite(params.airspeed))
    fail("expected an airspeed > 0 m/s, found " + std::to_string(params.airspeed));
  if (!(params.sample_interval > 0.0) || !std::isfinite(params.sample_interval))
    fail("expected a sample interval > 0 s, found " + std::to_string(params.sample_interval));
  if (!(params.duration >= 0.0) || !std::isfinite(params.duration))
    fail("expected a duration >= 0 s, found " + std::to_string(params.duration));
  if (!std::isfinite(params.reference_height)) fail("the reference height is not finite");
  constexpr double kMaxSamples = 1e7;
  const double n_real = std::floor(params.duration / params.sample_interval) + 2.0;
  if (n_real > kMaxSamples)
    fail("duration / sample interval = " + std::to_string(n_real) + " samples, more than the limit of 1e7");
  Vector3d dir(params.direction.x(), 0.0, params.direction.z());
  if (!(dir.norm() > 0.0) || !dir.allFinite()) fail("the mean-wind direction has no horizontal part");
  axis_u_ = dir.normalized();
  axis_v_ = axis_u_.cross(Vector3d::UnitY());

  time_constants_ = findDrydenScales(params.reference_height, 1.0).length / params.airspeed;
  const auto n = static_cast<std::size_t>(n_real);
  samples_.resize(n);
  RandomStream rng(params.seed);

  // u: first order, ν_{k+1} = a ν_k + √(1 − a²) n_k, a = e^(−dt/T): exact for the autocorrelation e^(−τ/T).
  const double a_u = std::exp(-params.sample_interval / time_constants_[0]);
  const double b_u = std::sqrt(-std::expm1(-2.0 * params.sample_interval / time_constants_[0]));

  // v, w: (1 + √3 T s)/(1 + T s)², in time scaled by T: x1' = −x1 + x2, x2' = −x2 + n, ν = c·x with
  // c = (1 − √3, √3). Stationary covariance P = [[1/4, 1/4], [1/4, 1/2]] gives Var ν = 1 and
  // autocorrelation (1 − τ/2) e^(−τ). Transition Φ = e^(−h) [[1, h], [0, 1]], h = dt/T; the innovation
  // covariance Q = ∫₀ʰ e^(−2s) [[s², s], [s, 1]] ds = [[P(3,2h)/4, P(2,2h)/4], [., P(1,2h)/2]].
  const double sqrt3 = std::sqrt(3.0);
  const double c1 = 1.0 - sqrt3, c2 = sqrt3;  // ν = c1 x1 + c2 x2
  // One transverse filter, in scalars (this loop runs up to 1e7 times; no temporaries).
  struct Transverse {
    double phi11, phi12, phi22;  // Φ (phi21 = 0)
    double l11, l12, l22;        // innovation x = [[l11, l12], [0, l22]] (n1, n2), Cov = Q
    double x1, x2;
  };
  const auto makeTransverse = [&](double t_const) {
    const double h = params.sample_interval / t_const;
    const double e = std::exp(-h);
    Transverse tr{};
    tr.phi11 = e;
    tr.phi12 = h * e;
    tr.phi22 = e;
    const double q11 = lowerGammaRegularized(2, 2.0 * h) / 4.0;
    const double q12 = lowerGammaRegularized(1, 2.0 * h) / 4.0;
    const double q22 = lowerGammaRegularized(0, 2.0 * h) / 2.0;
    // Cholesky of Q by hand (2 × 2, positive definite for h > 0), x2 first for accuracy at small h.
    tr.l22 = std::sqrt(q22);
    tr.l12 = q12 / tr.l22;
    tr.l11 = std::sqrt(std::max(q11 - tr.l12 * tr.l12, 0.0));
    // Stationary start x ~ N(0, P): P = [[1/4, 1/4], [1/4, 1/2]] = M Mᵀ, M = [[1/2, 0], [1/2, 1/2]].
    const double n1 = rng.nextNormal(), n2 = rng.nextNormal();
    tr.x1 = 0.5 * n1;
    tr.x2 = 0.5 * n1 + 0.5 * n2;
    return tr;
  };
  const auto step = [&rng](Transverse& tr) {
    const double n1 = rng.nextNormal(), n2 = rng.nextNormal();
    const double x1 = tr.phi11 * tr.x1 + tr.phi12 * tr.x2 + tr.l11 * n1 + tr.l12 * n2;
    tr.x2 = tr.phi22 * tr.x2 + tr.l22 * n2;
    tr.x1 = x1;
  };

  double xu = rng.nextNormal();
  Transverse tv = makeTransverse(time_constants_[1]);
  Transverse tw = makeTransverse(time_constants_[2]);
  for (std::size_t k = 0; k < n; ++k) {
    samples_[k] = Vector3d(xu, c1 * tv.x1 + c2 * tv.x2, c1 * tw.x1 + c2 * tw.x2);
    xu = a_u * xu + b_u * rng.nextNormal();
    step(tv);
    step(tw);
  }
}

Vector3d DrydenTurbulence::at(double t, double height) const {
  if (!(t >= 0.0 && t <= params_.duration)) {
    std::ostringstream s;
    s << "Dryden turbulence: time " << t << " s is outside the precomputed series [0 s, " << params_.duration
      << " s]; set its duration to cover the run";
    throw std::out_of_range(s.str());
  }
  const double s = t / params_.sample_interval;
  const auto k = std::min(static_cast<std::size_t>(s), samples_.size() - 2);
  const double f = s - static_cast<double>(k);
  const Vector3d nu = (1.0 - f) * samples_[k] + f * samples_[k + 1];
  const Vector3d sigma = findDrydenScales(height, params_.wind_speed_20ft).sigma;
  return sigma[0] * nu[0] * axis_u_ + sigma[1] * nu[1] * axis_v_ + sigma[2] * nu[2] * Vector3d::UnitY();
}

Vector3d DrydenTurbulence::rateAlong(double t, double height, double vy) const {
  const double delta = 0.5 * params_.sample_interval;
  const double t1 = std::max(0.0, t - delta), t2 = std::min(params_.duration, t + delta);
  if (!(t2 > t1)) return Vector3d::Zero();
  return (at(t2, height + vy * (t2 - t)) - at(t1, height + vy * (t1 - t))) / (t2 - t1);
}

Vector3d WindField::at(const Vector3d& /*p_global*/, double t, double height) const {
  Vector3d v = constant;
  if (profile) v += profile->at(height);
  if (shear) v += shear->at(height);
  for (const auto& g : gusts) v += g.at(t);
  if (turbulence) v += turbulence->at(t, height);
  return v;
}

Vector3d WindField::rateAlong(const Vector3d& /*p_global*/, const Vector3d& v, double t, double height) const {
  Vector3d r = Vector3d::Zero();
  if (profile) r += profile->slope(height) * v.y();  // the height rises at v_y (flat Earth: height = Y)
  if (shear) r += shear->slope(height) * v.y();
  for (const auto& g : gusts) r += g.rate(t);
  if (turbulence) r += turbulence->rateAlong(t, height, v.y());
  return r;
}

}  // namespace ppsim
