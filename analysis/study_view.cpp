#include "analysis/study_view.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "core/errors.hpp"
#include "montecarlo/io/h5.hpp"

namespace ppsim::analysis {

namespace {

constexpr std::uint8_t kOk = 1;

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
      if (status[r] == kOk && std::isfinite(v[r * C + c])) q.values.push_back(v[r * C + c]);
    out.push_back(std::move(q));
  }
}

}  // namespace

std::string StudyQuantity::label() const {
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
  if (!std::filesystem::exists(path)) throw ConfigError(path + ": expected a study file (made by ppsim mc), found no such file");
  h5::Handle file;
  H5E_BEGIN_TRY { file = h5::Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose); }
  H5E_END_TRY;
  if (file.id() < 0) throw ConfigError(path + ": expected a study file (made by ppsim mc), found a file HDF5 cannot open");
  const hid_t f = file.id();
  if (!h5::exists(f, "status/code") || !h5::exists(f, "keytimes/names") || !h5::exists(f, "keytimes/time"))
    throw ConfigError(path +
                      ": expected a study file (made by ppsim mc, with /status/code and /keytimes), found another kind of file");
  StudyView sv;
  sv.info.path = path;
  std::string complete;
  if (h5::exists(f, "meta")) {
    h5::Handle meta = h5::openGroup(f, "meta");
    sv.info.ppsim_version = stringAttribute(meta.id(), "ppsim_version");
    sv.info.config_path = stringAttribute(meta.id(), "config_path");
    sv.info.dispersion_path = stringAttribute(meta.id(), "dispersion_path");
    sv.info.seed = stringAttribute(meta.id(), "seed_text");
    sv.info.runs_text = stringAttribute(meta.id(), "runs_text");
    sv.info.created_utc = stringAttribute(meta.id(), "created_utc");
    complete = stringAttribute(meta.id(), "complete");
  }
  if (!h5::exists(f, "statistics") || complete == "false")
    throw ConfigError(path +
                      ": expected a complete study, found one without /statistics (it was interrupted or is still running); "
                      "finish it with the same `ppsim mc ... --out " +
                      path + " --resume` first");
  const std::vector<std::uint8_t> status = h5::readU8(f, "status/code");
  sv.info.runs = status.size();
  sv.info.ok = static_cast<std::size_t>(std::count(status.begin(), status.end(), kOk));

  readColumns(f, "keytimes/names", "keytimes/time", {}, QuantityKind::KeyTime, status, sv.quantities);
  if (h5::exists(f, "phases/names") && h5::exists(f, "phases/duration")) {
    const std::vector<std::string> names = h5::readStrings(f, "phases/names");
    const auto column = [&](const std::string& name) {
      return h5::exists(f, "phases/" + name) ? h5::readStrings(f, "phases/" + name) : std::vector<std::string>(names.size());
    };
    const std::vector<std::string> start = column("start"), end = column("end"), start_pick = column("start_pick"),
                                   end_pick = column("end_pick");
    for (std::size_t i = 0; i < names.size(); ++i) {
      Phase p;
      p.name = names[i];
      if (i < start.size()) p.start = splitEvents(start[i]);
      if (i < end.size()) p.end = splitEvents(end[i]);
      p.start_last = i < start_pick.size() && start_pick[i] == "last";
      p.end_last = i < end_pick.size() && end_pick[i] == "last";
      sv.phases.push_back(std::move(p));
    }
    readColumns(f, "phases/names", "phases/duration", {}, QuantityKind::Phase, status, sv.quantities);
  }
  if (h5::exists(f, "outputs/names") && h5::exists(f, "outputs/values")) {
    std::vector<std::string> units;
    if (h5::exists(f, "outputs/units")) units = h5::readStrings(f, "outputs/units");
    readColumns(f, "outputs/names", "outputs/values", units, QuantityKind::Output, status, sv.quantities);
  }
  return sv;
}

}  // namespace ppsim::analysis
