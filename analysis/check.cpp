#include "analysis/check.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

#include <boost/math/distributions/fisher_f.hpp>
#include <boost/math/distributions/normal.hpp>

#include "analysis/statistics.hpp"
#include "core/errors.hpp"

namespace ppsim::analysis {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}
}  // namespace

RatioBounds sigmaRatioBounds(std::size_t n_new, std::size_t n_base, double confidence) {
  if (n_new < 2 || n_base < 2 || !(confidence > 0.0 && confidence < 1.0)) return {kNaN, kNaN};
  // s_a²/s_b² ~ F(n_a − 1, n_b − 1) for two normal samples of one variance.
  const boost::math::fisher_f F(static_cast<double>(n_new - 1), static_cast<double>(n_base - 1));
  const double tail = 0.5 * (1.0 - confidence);
  return {std::sqrt(boost::math::quantile(F, tail)), std::sqrt(boost::math::quantile(boost::math::complement(F, tail)))};
}

SampleSummary summarizeSample(const std::vector<double>& values) {
  const Moments m = computeMoments(values);
  SampleSummary s;
  s.n = m.n;
  s.mean = m.n > 0 ? m.mean : kNaN;
  s.std = m.n > 1 ? m.std : kNaN;
  s.se_mean = m.n > 1 ? standardErrorOfMean(m) : kNaN;
  return s;
}

const char* verdictName(Verdict v) {
  switch (v) {
    case Verdict::Ok:
      return "ok";
    case Verdict::Moved:
      return "MOVED";
    case Verdict::New:
      return "NEW";
    case Verdict::Missing:
      return "MISSING";
  }
  return "?";
}

QuantityCheck checkQuantity(const SampleSummary& base, const SampleSummary& now, const Tolerance& tol) {
  QuantityCheck c;
  // Mean: d/√(se_a² + se_b²) against mean_z, and |d| against abs_mean.
  c.shift = now.mean - base.mean;
  c.se = std::hypot(now.se_mean, base.se_mean);
  if (c.shift == 0.0)
    c.shift_se = 0.0;
  else
    c.shift_se = c.se > 0.0 ? c.shift / c.se : std::copysign(std::numeric_limits<double>::infinity(), c.shift);
  c.mean_significant = std::abs(c.shift_se) > tol.mean_z;
  c.mean_beyond_tolerance = std::abs(c.shift) > tol.abs_mean;
  // σ: s_a/s_b against the F bounds, and |s_a − s_b| against abs_std.
  if (now.std == base.std)
    c.ratio = 1.0;
  else
    c.ratio = base.std > 0.0 ? now.std / base.std : std::numeric_limits<double>::infinity();
  c.bounds = sigmaRatioBounds(now.n, base.n, tol.sigma_confidence);
  c.sigma_significant = c.ratio < c.bounds.lo || c.ratio > c.bounds.hi;
  c.sigma_beyond_tolerance = std::abs(now.std - base.std) > tol.abs_std;
  return c;
}

double detectableShift(double se, double mean_z, double power) {
  const boost::math::normal Z;
  return (mean_z + boost::math::quantile(Z, power)) * se;
}

RatioBounds detectableSigmaRatio(std::size_t n_new, std::size_t n_base, double confidence, double power) {
  const RatioBounds b = sigmaRatioBounds(n_new, n_base, confidence);
  if (std::isnan(b.lo)) return b;
  const boost::math::fisher_f F(static_cast<double>(n_new - 1), static_cast<double>(n_base - 1));
  return {b.lo / std::sqrt(boost::math::quantile(F, power)), b.hi / std::sqrt(boost::math::quantile(F, 1.0 - power))};
}

Detectability findDetectability(const SampleSummary& base, const SampleSummary& now, const Tolerance& tol, double power) {
  Detectability d;
  d.power = power;
  const double se = std::hypot(base.se_mean, now.se_mean);
  d.shift = detectableShift(se, tol.mean_z, power);
  d.ratio = detectableSigmaRatio(now.n, base.n, tol.sigma_confidence, power);
  d.mean_underpowered = d.shift > tol.abs_mean;
  d.sigma_underpowered = std::max((d.ratio.hi - 1.0) * base.std, (1.0 - d.ratio.lo) * base.std) > tol.abs_std;
  // (mean_z + z_p)² (s_b²/n_b + s_a²/n) = abs_mean², solved for n; and for n_a = n_b = n.
  const double k = tol.abs_mean / detectableShift(1.0, tol.mean_z, power);
  const double room = k * k - base.se_mean * base.se_mean;
  const double var_now = now.std * now.std, var_base = base.std * base.std;
  if (var_now == 0.0)
    d.runs_for_tolerance = room >= 0.0 ? 2.0 : std::numeric_limits<double>::infinity();
  else
    d.runs_for_tolerance = room > 0.0 ? std::max(2.0, std::ceil(var_now / room)) : std::numeric_limits<double>::infinity();
  d.runs_both = k > 0.0 ? std::max(2.0, std::ceil((var_now + var_base) / (k * k))) : std::numeric_limits<double>::infinity();
  return d;
}

CheckReport checkStudy(const StudyView& study, const Baseline& baseline, double power) {
  CheckReport rep;
  rep.power = power;
  const auto unitText = [](const std::string& u) { return u.empty() ? std::string() : " " + u; };
  for (const BaselineEntry& e : baseline.entries) {
    CheckRow row;
    row.kind = e.kind;
    row.name = e.name;
    row.unit = e.unit;
    row.base = e.summary;
    row.tolerance = e.tolerance;
    const StudyQuantity* q = study.find(e.kind, e.name);
    if (q && e.kind == QuantityKind::Output && !e.unit.empty() && e.unit != q->unit)
      throw ConfigError(baseline.path + ":" + std::to_string(e.line) + ": outputs." + e.name +
                        ".unit: expected the study's unit \"" + q->unit + "\", found \"" + e.unit + "\"");
    if (q) {
      row.unit = q->unit;
      row.now = summarizeSample(q->values);
    }
    if (!q) {
      row.verdict = Verdict::Missing;
      row.why = "not in the study";
    } else if (row.now->n < 2) {
      row.verdict = Verdict::Missing;
      row.why = row.now->n == 0 ? "no ok run reached it" : "only 1 ok run reached it";
    } else {
      row.check = checkQuantity(*row.base, *row.now, row.tolerance);
      row.detect = findDetectability(*row.base, *row.now, row.tolerance, power);
      if (row.detect.underpowered()) ++rep.underpowered;
      const QuantityCheck& c = row.check;
      row.verdict = c.moved() ? Verdict::Moved : Verdict::Ok;
      const std::string u = unitText(row.unit);
      if (c.mean_moved())
        row.why += "mean " + fmt("%+.4g", c.shift) + u + " = " + fmt("%+.3g", c.shift_se) + " SE (limit " +
                   fmt("%.3g", row.tolerance.mean_z) + "), beyond " + fmt("%.4g", row.tolerance.abs_mean) + u;
      if (c.sigma_moved())
        row.why += std::string(row.why.empty() ? "" : "; ") + "σ " + fmt("%.4g", row.base->std) + " -> " +
                   fmt("%.4g", row.now->std) + u + " (ratio " + fmt("%.3g", c.ratio) + " outside [" + fmt("%.3g", c.bounds.lo) +
                   ", " + fmt("%.3g", c.bounds.hi) + "]), beyond " + fmt("%.4g", row.tolerance.abs_std) + u;
      // Significant but within the engineering tolerance: ok, and said so.
      if (!c.moved() && (c.mean_significant || c.sigma_significant))
        row.why = std::string("significant but within the tolerance (") + (c.mean_significant ? "mean" : "") +
                  (c.mean_significant && c.sigma_significant ? ", " : "") + (c.sigma_significant ? "σ" : "") + ")";
    }
    rep.rows.push_back(std::move(row));
  }
  for (const StudyQuantity& q : study.quantities) {
    if (q.kind == QuantityKind::Output) continue;
    bool known = false;
    for (const BaselineEntry& e : baseline.entries) known = known || (e.kind == q.kind && e.name == q.name);
    if (known) continue;
    const SampleSummary s = summarizeSample(q.values);
    if (s.n < 2) continue;  // nothing a baseline could hold
    CheckRow row;
    row.kind = q.kind;
    row.name = q.name;
    row.unit = q.unit;
    row.verdict = Verdict::New;
    row.now = s;
    row.tolerance = baseline.tolerance;
    row.why = "not in the baseline";
    rep.rows.push_back(std::move(row));
  }
  for (const CheckRow& r : rep.rows) {
    switch (r.verdict) {
      case Verdict::Ok:
        ++rep.ok;
        break;
      case Verdict::Moved:
        ++rep.moved;
        break;
      case Verdict::New:
        ++rep.added;
        break;
      case Verdict::Missing:
        ++rep.missing;
        break;
    }
  }
  return rep;
}

}  // namespace ppsim::analysis
