#include "analysis/study_view.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/errors.hpp"
#include "montecarlo/io/h5.hpp"
#include "montecarlo/io/study_layout.hpp"

namespace ppsim::analysis {

namespace {

std::string stringAttribute(hid_t obj, const std::string& name) {
  if (!h5::hasAttribute(obj, name)) return "";
  h5::Handle attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose);
  h5::Handle type(H5Aget_type(attr.id()), H5Tclose);
  if (H5Tget_class(type.id()) != H5T_STRING) return "";
  return h5::readStringAttribute(obj, name);
}

// The columns of an (N × C) table over the ok rows, one quantity per name.
void readColumns(hid_t f, const std::string& names_path, const std::string& values_path, const std::vector<std::string>& units,
                 QuantityKind kind, const std::vector<std::uint8_t>& status, std::vector<StudyQuantity>& out) {
  const std::vector<std::string> names = h5::readStrings(f, names_path);
  std::vector<hsize_t> dims;
  const std::vector<double> v = h5::readDoubles(f, values_path, &dims);
  const std::size_t N = dims.empty() ? 0 : dims[0], C = dims.size() > 1 ? dims[1] : (N > 0 ? 1 : 0);
  const std::size_t cols = std::min(C, names.size());
  for (std::size_t c = 0; c < cols; ++c) {
    StudyQuantity q;
    q.kind = kind;
    q.name = names[c];
    q.unit = c < units.size() ? units[c] : "s";
    for (std::size_t r = 0; r < std::min(N, status.size()); ++r)
      if (status[r] == static_cast<std::uint8_t>(RunCode::Ok) && std::isfinite(v[r * C + c])) q.values.push_back(v[r * C + c]);
    out.push_back(std::move(q));
  }
}

}  // namespace

std::string quantityLabel(QuantityKind kind, const std::string& name) {
  switch (kind) {
    case QuantityKind::KeyTime:
      return name;
    case QuantityKind::Phase:
      return "phase:" + name;
    case QuantityKind::Output:
      return "output:" + name;
  }
  return name;
}

const StudyQuantity* StudyView::find(QuantityKind kind, const std::string& name) const {
  for (const StudyQuantity& q : quantities)
    if (q.kind == kind && q.name == name) return &q;
  return nullptr;
}

StudyView readStudyView(const std::string& path) {
  using namespace layout;
  const h5::Handle file = openStudy(path, StudyAccess::ReadOnly);
  const hid_t f = file.id();
  StudyView sv;
  sv.info.path = path;
  std::string complete;
  {
    h5::Handle meta = h5::openGroup(f, kMeta);
    sv.info.ppsim_version = stringAttribute(meta.id(), kMetaPpsimVersion);
    sv.info.config_path = stringAttribute(meta.id(), kMetaConfigPath);
    sv.info.dispersion_path = stringAttribute(meta.id(), kMetaDispersionPath);
    sv.info.seed = stringAttribute(meta.id(), kMetaSeedText);
    sv.info.runs_text = stringAttribute(meta.id(), kMetaRunsText);
    sv.info.created_utc = stringAttribute(meta.id(), kMetaCreated);
    complete = stringAttribute(meta.id(), kMetaComplete);
  }
  if (!h5::exists(f, kStatistics) || complete == kFalse)
    throw ConfigError(path +
                      ": expected a complete study, found one without /statistics (it was interrupted or is still running); "
                      "finish it with the same `ppsim mc ... --out " +
                      path + " --resume` first");
  const std::vector<std::uint8_t> status = h5::readU8(f, kStatusCode);
  sv.info.runs = status.size();
  sv.info.ok = static_cast<std::size_t>(std::count(status.begin(), status.end(), static_cast<std::uint8_t>(RunCode::Ok)));

  readColumns(f, kKeyTimeNames, kKeyTimeTime, {}, QuantityKind::KeyTime, status, sv.quantities);
  if (h5::exists(f, kPhaseNames) && h5::exists(f, kPhaseDuration)) {
    const std::vector<std::string> names = h5::readStrings(f, kPhaseNames);
    const auto column = [&](const char* dataset) {
      return h5::exists(f, dataset) ? h5::readStrings(f, dataset) : std::vector<std::string>(names.size());
    };
    const std::vector<std::string> start = column(kPhaseStart), end = column(kPhaseEnd), start_pick = column(kPhaseStartPick),
                                   end_pick = column(kPhaseEndPick);
    for (std::size_t i = 0; i < names.size(); ++i) {
      Phase p;
      p.name = names[i];
      if (i < start.size()) p.start = splitEvents(start[i]);
      if (i < end.size()) p.end = splitEvents(end[i]);
      p.start_last = i < start_pick.size() && start_pick[i] == kPickLast;
      p.end_last = i < end_pick.size() && end_pick[i] == kPickLast;
      sv.phases.push_back(std::move(p));
    }
    readColumns(f, kPhaseNames, kPhaseDuration, {}, QuantityKind::Phase, status, sv.quantities);
  }
  if (h5::exists(f, kOutputNames) && h5::exists(f, kOutputValues)) {
    std::vector<std::string> units;
    if (h5::exists(f, kOutputUnits)) units = h5::readStrings(f, kOutputUnits);
    readColumns(f, kOutputNames, kOutputValues, units, QuantityKind::Output, status, sv.quantities);
  }
  return sv;
}

}  // namespace ppsim::analysis
