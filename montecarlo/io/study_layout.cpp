#include "montecarlo/io/study_layout.hpp"

#include <filesystem>

#include "core/errors.hpp"

namespace ppsim {

namespace layout {

std::string trajectoryGroup(std::size_t run) { return std::string(kTrajectories) + "/" + std::to_string(run); }

const std::vector<const char*>& studyDatasets() {
  static const std::vector<const char*> d{kInputValues, kStatusCode, kKeyTimeNames, kKeyTimeTime};
  return d;
}

const std::vector<Name>& allNames() {
#define N(identifier) \
  Name { #identifier, identifier }
  static const std::vector<Name> names{
      N(kMeta),
      N(kInputs),
      N(kStatus),
      N(kOutputs),
      N(kKeyTimes),
      N(kPhases),
      N(kTrajectories),
      N(kStatistics),
      N(kComparison),
      N(kInputNames),
      N(kInputUnits),
      N(kInputPaths),
      N(kInputDistributions),
      N(kInputConfigValues),
      N(kInputRelative),
      N(kInputValues),
      N(kInputLabels),
      N(kInputNominalValues),
      N(kStatusCode),
      N(kStatusReason),
      N(kStatusWallTime),
      N(kStatusEndTime),
      N(kStatusSteps),
      N(kStatusRhsEvaluations),
      N(kStatusOtherEvaluations),
      N(kStatusStream),
      N(kStatusIndex),
      N(kRunStatus),
      N(kOutputNames),
      N(kOutputUnits),
      N(kOutputValues),
      N(kKeyTimeNames),
      N(kKeyTimeTime),
      N(kKeyTimePosition),
      N(kKeyTimeVelocity),
      N(kPhaseNames),
      N(kPhaseStart),
      N(kPhaseEnd),
      N(kPhaseStartPick),
      N(kPhaseEndPick),
      N(kPhaseDuration),
      N(kPickFirst),
      N(kPickLast),
      N(kTrajectoryTime),
      N(kBodies),
      N(kBodyPosition),
      N(kBodyVelocity),
      N(kBodyQuaternion),
      N(kBodyAttitude),
      N(kBodyAngularVelocity),
      N(kLines),
      N(kLineLength),
      N(kLineTension),
      N(kParachutes),
      N(kParachuteDragArea),
      N(kParachuteReefStage),
      N(kParachutePhase),
      N(kEnergy),
      N(kEnergyKinetic),
      N(kEnergyPotential),
      N(kEnergyWorkNc),
      N(kTrajectoriesInterval),
      N(kStatisticsQuantileLevels),
      N(kStatisticsRunsOk),
      N(kStatisticsRunsFailed),
      N(kStatisticsKeyTimes),
      N(kStatisticsPhases),
      N(kStatisticsOutputs),
      N(kStatisticsEnvelopes),
      N(kStatisticsRequirements),
      N(kStatisticsSobol),
      N(kStatisticsOver),
      N(kStatisticsQuantileMethod),
      N(kStatisticsBootstrapResamples),
      N(kStatisticsBootstrapConfidence),
      N(kStatisticsBootstrapSeed),
      N(kSummaryN),
      N(kSummaryMean),
      N(kSummaryStd),
      N(kSummaryMin),
      N(kSummaryMax),
      N(kSummarySeMean),
      N(kSummarySeStd),
      N(kSummaryQuantiles),
      N(kSummaryQuantileCi),
      N(kEnvelopeTime),
      N(kEnvelopeRuns),
      N(kRequirementName),
      N(kRequirementQuantity),
      N(kRequirementBound),
      N(kRequirementMin),
      N(kRequirementMax),
      N(kRequirementProbability),
      N(kRequirementConfidence),
      N(kRequirementRuns),
      N(kRequirementViolations),
      N(kRequirementOutside),
      N(kRequirementFailed),
      N(kRequirementNotReached),
      N(kRequirementExcluded),
      N(kRequirementEstimate),
      N(kRequirementCiLow),
      N(kRequirementCiHigh),
      N(kRequirementUpper),
      N(kRequirementLower),
      N(kRequirementVerdict),
      N(kRequirementRunsNeeded),
      N(kSobolParameters),
      N(kSobolQuantities),
      N(kSobolBlocks),
      N(kSobolVariance),
      N(kSobolFirst),
      N(kSobolFirstCi),
      N(kSobolTotal),
      N(kSobolTotalCi),
      N(kSobolBaseRows),
      N(kSobolEstimators),
      N(kComparisonTestsPath),
      N(kComparisonCreated),
      N(kComparisonIllustrative),
      N(kComparisonVerdict),
      N(kComparisonEnvelope),
      N(kComparisonZ),
      N(kComparisonPercentile),
      N(kComparisonQuantileMethod),
      N(kComparisonWarnings),
      N(kComparisonQuantity),
      N(kComparisonDropId),
      N(kComparisonN),
      N(kComparisonTestValue),
      N(kComparisonMean),
      N(kComparisonStd),
      N(kComparisonLo3Sigma),
      N(kComparisonHi3Sigma),
      N(kComparisonQuantileLo),
      N(kComparisonQuantileHi),
      N(kComparisonMin),
      N(kComparisonMax),
      N(kComparisonInside3Sigma),
      N(kComparisonInsideQuantiles),
      N(kComparisonInsideMinMax),
      N(kUnits),
      N(kMeaning),
      N(kPerColumnUnits),
      N(kMetaPpsimVersion),
      N(kMetaKind),
      N(kMetaConfigPath),
      N(kMetaConfigText),
      N(kMetaDispersionPath),
      N(kMetaDispersionText),
      N(kMetaSeed),
      N(kMetaRuns),
      N(kMetaSeedText),
      N(kMetaRunsText),
      N(kMetaSampling),
      N(kMetaNominalRun),
      N(kMetaThreads),
      N(kMetaRanks),
      N(kMetaShard),
      N(kMetaShardIndex),
      N(kMetaShardCount),
      N(kMetaShardRule),
      N(kMetaKeepTrajectories),
      N(kMetaTrajectoryInterval),
      N(kMetaTrajectoryCompression),
      N(kMetaCreated),
      N(kMetaSessions),
      N(kMetaComplete),
      N(kMetaFinished),
      N(kMetaAttitudeConvention),
      N(kMetaMergedFrom),
      N(kMetaMergedShardCount),
      N(kMetaIntegrator),
      N(kMetaStep),
      N(kStudyKind),
      N(kTrue),
      N(kFalse),
      N(kKeepAll),
      N(kAttitudeConvention),
  };
#undef N
  return names;
}

const std::vector<Code>& runCodes() {
  static const std::vector<Code> codes{{"NotRun", RunCode::NotRun}, {"Ok", RunCode::Ok}, {"Failed", RunCode::Failed}};
  return codes;
}

}  // namespace layout

namespace {

// What the file at `f` is when it is not a study ("" when it is one).
std::string notAStudy(hid_t f) {
  using namespace layout;
  const bool study_kind = h5::exists(f, kMeta) && [&] {
    h5::Handle meta = h5::openGroup(f, kMeta);
    return h5::hasAttribute(meta.id(), kMetaKind) && h5::readStringAttribute(meta.id(), kMetaKind) == kStudyKind;
  }();
  if (!study_kind) {
    if (h5::exists(f, kRunStatus) && h5::exists(f, trajectoryGroup(0)))
      return "the output of ppsim run (one run, no /meta kind = \"" + std::string(kStudyKind) + "\")";
    return "another kind of HDF5 file (no /meta kind = \"" + std::string(kStudyKind) + "\")";
  }
  for (const char* d : studyDatasets())
    if (!h5::exists(f, d)) return "a damaged study without /" + std::string(d);
  // The per-run tables agree: one row per run (as /status/code has), and the columns their name lists say.
  const auto rows = [](const std::vector<hsize_t>& shape) { return shape.empty() ? hsize_t{0} : shape[0]; };
  const std::vector<hsize_t> code = h5::shapeOf(f, kStatusCode);
  if (code.size() != 1) return "a damaged study: /" + std::string(kStatusCode) + " is not a vector";
  const hsize_t n = code[0];
  const auto table = [&](const char* path, const char* names) -> std::string {
    if (!h5::exists(f, path)) return "";
    const std::vector<hsize_t> shape = h5::shapeOf(f, path);
    if (shape.size() != 2 || rows(shape) != n)
      return "a damaged study: /" + std::string(path) + " has " + std::to_string(rows(shape)) + " rows" +
             (shape.size() == 2 ? "" : " (not a table)") + ", expected " + std::to_string(n) + " (one per run, as /" +
             kStatusCode + ")";
    if (names && h5::exists(f, names) && h5::shapeOf(f, names) != std::vector<hsize_t>{shape[1]})
      return "a damaged study: /" + std::string(path) + " has " + std::to_string(shape[1]) + " columns, expected as many as /" +
             names + " names";
    return "";
  };
  for (const auto& [path, names] : {std::pair<const char*, const char*>{kInputValues, kInputNames},
                                    {kKeyTimeTime, kKeyTimeNames},
                                    {kOutputValues, kOutputNames},
                                    {kPhaseDuration, kPhaseNames}})
    if (std::string why = table(path, names); !why.empty()) return why;
  return "";
}

}  // namespace

h5::Handle openStudy(const std::string& path, StudyAccess access, const std::string& purpose) {
  const std::string expected = path + ": expected a study file (made by ppsim mc)" + purpose + ", found ";
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw ConfigError(expected + "no such file");
  if (std::filesystem::is_directory(path, ec)) throw ConfigError(expected + "a directory");
  h5::Handle file;
  h5::silenceDiagnostics();
  {
    h5::Handle fapl = access == StudyAccess::ReadWrite ? h5::makeFileAccess() : h5::Handle();
    const hid_t props = access == StudyAccess::ReadWrite ? fapl.id() : H5P_DEFAULT;
    const unsigned flags = access == StudyAccess::ReadWrite ? H5F_ACC_RDWR : H5F_ACC_RDONLY;
    H5E_BEGIN_TRY { file = h5::Handle(H5Fopen(path.c_str(), flags, props), H5Fclose); }
    H5E_END_TRY;
  }
  if (file.id() < 0) throw ConfigError(expected + "a file HDF5 cannot open");
  const std::string what = notAStudy(file.id());
  if (!what.empty()) throw ConfigError(expected + what);
  return file;
}

}  // namespace ppsim
