// The vocabulary of ppsim's HDF5 files, once (layout: docs/output.md): the dataset paths, group names and
// /meta fields of a dispersion study (`ppsim mc`) and of a single run (`ppsim run`), the run codes of
// /status/code, and the one check that a file is a study (openStudy). Every C++ reader and writer uses
// these names; the report's Python reads them from ppsim_report/layout.py, which tools/write_layout_py
// generates from this list (the ctest Layout.PythonIsGenerated fails when the committed copy differs).
//
// Paths are from the file's root ("status/code") unless a section says they are relative to a group.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "montecarlo/io/h5.hpp"

namespace ppsim {

// /status/code values.
enum class RunCode : std::uint8_t { NotRun = 0, Ok = 1, Failed = 2 };

namespace layout {

// --- Groups at the root ---
inline constexpr char kMeta[] = "meta";
inline constexpr char kInputs[] = "inputs";
inline constexpr char kStatus[] = "status";
inline constexpr char kOutputs[] = "outputs";
inline constexpr char kKeyTimes[] = "keytimes";
inline constexpr char kPhases[] = "phases";
inline constexpr char kTrajectories[] = "trajectories";  // /trajectories/<run>: trajectoryGroup(run)
inline constexpr char kStatistics[] = "statistics";
inline constexpr char kComparison[] = "comparison";  // written by `ppsim compare` (docs/compare_check.md)

// --- /inputs [P] and [N,P] ---
inline constexpr char kInputNames[] = "inputs/names";
inline constexpr char kInputUnits[] = "inputs/units";
inline constexpr char kInputPaths[] = "inputs/paths";
inline constexpr char kInputDistributions[] = "inputs/distributions";
inline constexpr char kInputConfigValues[] = "inputs/config_values";
inline constexpr char kInputRelative[] = "inputs/relative";
inline constexpr char kInputValues[] = "inputs/values";
inline constexpr char kInputLabels[] = "inputs/labels";                 // [P]: a choice's labels as a JSON array, "" for a number
inline constexpr char kInputNominalValues[] = "inputs/nominal_values";  // [P]: the nominal run's values

// --- /status [N] (a study), or [1] (a run) ---
inline constexpr char kStatusCode[] = "status/code";  // uint8: RunCode
inline constexpr char kStatusReason[] = "status/reason";
inline constexpr char kStatusWallTime[] = "status/wall_time";
inline constexpr char kStatusEndTime[] = "status/end_time";
inline constexpr char kStatusSteps[] = "status/steps";
// Evaluations of the model: the integrator's right-hand sides, and the rest (event location, output samples).
inline constexpr char kStatusRhsEvaluations[] = "status/rhs_evaluations";
inline constexpr char kStatusOtherEvaluations[] = "status/other_evaluations";
inline constexpr char kStatusStream[] = "status/stream";
inline constexpr char kStatusIndex[] = "status/index";
inline constexpr char kRunStatus[] = "status/status";  // `ppsim run` only: ["ok"] or ["failed: <reason>"]

// --- /outputs ---
inline constexpr char kOutputNames[] = "outputs/names";
inline constexpr char kOutputUnits[] = "outputs/units";
inline constexpr char kOutputValues[] = "outputs/values";

// --- /keytimes ---
inline constexpr char kKeyTimeNames[] = "keytimes/names";
inline constexpr char kKeyTimeTime[] = "keytimes/time";
inline constexpr char kKeyTimePosition[] = "keytimes/position";
inline constexpr char kKeyTimeVelocity[] = "keytimes/velocity";

// --- /phases ---
inline constexpr char kPhaseNames[] = "phases/names";
inline constexpr char kPhaseStart[] = "phases/start";
inline constexpr char kPhaseEnd[] = "phases/end";
inline constexpr char kPhaseStartPick[] = "phases/start_pick";
inline constexpr char kPhaseEndPick[] = "phases/end_pick";
inline constexpr char kPhaseDuration[] = "phases/duration";
// The values of start_pick and end_pick.
inline constexpr char kPickFirst[] = "first";
inline constexpr char kPickLast[] = "last";

// --- A trajectory, relative to its group (/trajectories/<run>) ---
inline constexpr char kTrajectoryTime[] = "t";
inline constexpr char kBodies[] = "bodies";  // bodies/<body>/<signal>
inline constexpr char kBodyPosition[] = "position";
inline constexpr char kBodyVelocity[] = "velocity";
inline constexpr char kBodyQuaternion[] = "quaternion";
inline constexpr char kBodyAttitude[] = "attitude";
inline constexpr char kBodyAngularVelocity[] = "angular_velocity";
inline constexpr char kLines[] = "lines";  // lines/<line>/<signal>
inline constexpr char kLineLength[] = "length";
inline constexpr char kLineTension[] = "tension";
inline constexpr char kParachutes[] = "parachutes";  // parachutes/<parachute>/<signal>
inline constexpr char kParachuteDragArea[] = "drag_area";
inline constexpr char kParachuteReefStage[] = "reef_stage";  // the reef stages cut so far, 0 … R
inline constexpr char kParachutePhase[] = "phase";           // 0 packed, 1 inflating, 2 reefed, 3 inflated
inline constexpr char kEnergy[] = "energy";                  // energy/<signal>
inline constexpr char kEnergyKinetic[] = "kinetic";
inline constexpr char kEnergyPotential[] = "potential";
inline constexpr char kEnergyWorkNc[] = "work_nc";
// Attribute of /trajectories.
inline constexpr char kTrajectoriesInterval[] = "interval_s";

// --- /statistics ---
inline constexpr char kStatisticsQuantileLevels[] = "statistics/quantile_levels";
inline constexpr char kStatisticsRunsOk[] = "statistics/runs_ok";
inline constexpr char kStatisticsRunsFailed[] = "statistics/runs_failed";
inline constexpr char kStatisticsKeyTimes[] = "statistics/keytimes";  // …/<event>/<summary member>
inline constexpr char kStatisticsPhases[] = "statistics/phases";
inline constexpr char kStatisticsOutputs[] = "statistics/outputs";
inline constexpr char kStatisticsEnvelopes[] = "statistics/envelopes";
inline constexpr char kStatisticsRequirements[] = "statistics/requirements";  // R rows, one per [[requirement]]
inline constexpr char kStatisticsSobol[] = "statistics/sobol";                // --sampling saltelli only
// The attributes of /statistics.
inline constexpr char kStatisticsOver[] = "over";
inline constexpr char kStatisticsQuantileMethod[] = "quantile_method";
inline constexpr char kStatisticsBootstrapResamples[] = "bootstrap_resamples";
inline constexpr char kStatisticsBootstrapConfidence[] = "bootstrap_confidence";
inline constexpr char kStatisticsBootstrapSeed[] = "bootstrap_seed";
// The members of one quantity's summary, relative to its group (/statistics/keytimes/<event>).
inline constexpr char kSummaryN[] = "n";
inline constexpr char kSummaryMean[] = "mean";
inline constexpr char kSummaryStd[] = "std";
inline constexpr char kSummaryMin[] = "min";
inline constexpr char kSummaryMax[] = "max";
inline constexpr char kSummarySeMean[] = "se_mean";
inline constexpr char kSummarySeStd[] = "se_std";
inline constexpr char kSummaryQuantiles[] = "quantiles";
inline constexpr char kSummaryQuantileCi[] = "quantile_ci";
// The envelopes, relative to /statistics/envelopes: t, runs, and <signal>/{n, mean, std, quantiles} (the
// summary members above), <signal> a trajectory path such as bodies/payload/position.
inline constexpr char kEnvelopeTime[] = "t";
inline constexpr char kEnvelopeRuns[] = "runs";

// /statistics/requirements, relative to it (docs/output.md): columns [R].
inline constexpr char kRequirementName[] = "name";
inline constexpr char kRequirementQuantity[] = "quantity";
inline constexpr char kRequirementBound[] = "bound";
inline constexpr char kRequirementMin[] = "min";
inline constexpr char kRequirementMax[] = "max";
inline constexpr char kRequirementProbability[] = "probability";
inline constexpr char kRequirementConfidence[] = "confidence";
inline constexpr char kRequirementRuns[] = "runs";
inline constexpr char kRequirementViolations[] = "violations";
inline constexpr char kRequirementOutside[] = "outside";
inline constexpr char kRequirementFailed[] = "failed";
inline constexpr char kRequirementNotReached[] = "not_reached";
inline constexpr char kRequirementExcluded[] = "excluded";
inline constexpr char kRequirementEstimate[] = "estimate";
inline constexpr char kRequirementCiLow[] = "ci_low";
inline constexpr char kRequirementCiHigh[] = "ci_high";
inline constexpr char kRequirementUpper[] = "upper_bound";
inline constexpr char kRequirementLower[] = "lower_bound";
inline constexpr char kRequirementVerdict[] = "verdict";
inline constexpr char kRequirementRunsNeeded[] = "runs_needed";
// /statistics/sobol, relative to it: parameters [P], quantities [Q], and [Q, P] (and [Q, P, 2]) tables.
inline constexpr char kSobolParameters[] = "parameters";
inline constexpr char kSobolQuantities[] = "quantities";
inline constexpr char kSobolBlocks[] = "blocks";
inline constexpr char kSobolVariance[] = "variance";
inline constexpr char kSobolFirst[] = "first";
inline constexpr char kSobolFirstCi[] = "first_ci";
inline constexpr char kSobolTotal[] = "total";
inline constexpr char kSobolTotalCi[] = "total_ci";
inline constexpr char kSobolBaseRows[] = "base_rows";     // attribute: N
inline constexpr char kSobolEstimators[] = "estimators";  // attribute: the formulas

// --- /comparison, relative to it (docs/compare_check.md) ---
// Attributes.
inline constexpr char kComparisonTestsPath[] = "tests_path";
inline constexpr char kComparisonCreated[] = "created_utc";
inline constexpr char kComparisonIllustrative[] = "illustrative";
inline constexpr char kComparisonVerdict[] = "verdict";
inline constexpr char kComparisonEnvelope[] = "envelope";
inline constexpr char kComparisonZ[] = "z";                    // also the column z
inline constexpr char kComparisonPercentile[] = "percentile";  // also the column percentile
inline constexpr char kComparisonQuantileMethod[] = "quantile_method";
inline constexpr char kComparisonWarnings[] = "warnings";
// Columns [R], one row per test value.
inline constexpr char kComparisonQuantity[] = "quantity";
inline constexpr char kComparisonDropId[] = "drop_id";
inline constexpr char kComparisonN[] = "n";
inline constexpr char kComparisonTestValue[] = "test_value";
inline constexpr char kComparisonMean[] = "mean";
inline constexpr char kComparisonStd[] = "std";
inline constexpr char kComparisonLo3Sigma[] = "lo_3sigma";
inline constexpr char kComparisonHi3Sigma[] = "hi_3sigma";
inline constexpr char kComparisonQuantileLo[] = "q_lo";
inline constexpr char kComparisonQuantileHi[] = "q_hi";
inline constexpr char kComparisonMin[] = "min";
inline constexpr char kComparisonMax[] = "max";
inline constexpr char kComparisonInside3Sigma[] = "inside_3sigma";
inline constexpr char kComparisonInsideQuantiles[] = "inside_quantiles";
inline constexpr char kComparisonInsideMinMax[] = "inside_minmax";

// --- Attributes of every dataset ---
inline constexpr char kUnits[] = "units";
inline constexpr char kMeaning[] = "meaning";
inline constexpr char kPerColumnUnits[] = "per column: see the units dataset beside this one";

// --- /meta attributes ---
inline constexpr char kMetaPpsimVersion[] = "ppsim_version";
inline constexpr char kMetaKind[] = "kind";  // a study: kStudyKind
inline constexpr char kMetaConfigPath[] = "config_path";
inline constexpr char kMetaConfigText[] = "config_text";
inline constexpr char kMetaDispersionPath[] = "dispersion_path";
inline constexpr char kMetaDispersionText[] = "dispersion_text";
inline constexpr char kMetaSeed[] = "seed";  // uint64
inline constexpr char kMetaRuns[] = "runs";  // uint64
inline constexpr char kMetaSeedText[] = "seed_text";
inline constexpr char kMetaRunsText[] = "runs_text";
inline constexpr char kMetaSampling[] = "sampling";
inline constexpr char kMetaNominalRun[] = "nominal_run";  // kTrue / kFalse
inline constexpr char kMetaThreads[] = "threads";
inline constexpr char kMetaRanks[] = "ranks";
inline constexpr char kMetaShard[] = "shard";             // "k/N"
inline constexpr char kMetaShardIndex[] = "shard_index";  // k
inline constexpr char kMetaShardCount[] = "shard_count";  // N
inline constexpr char kMetaShardRule[] = "shard_rule";
inline constexpr char kMetaKeepTrajectories[] = "keep_trajectories";  // a number or "all"
inline constexpr char kMetaTrajectoryInterval[] = "trajectory_interval_s";
inline constexpr char kMetaTrajectoryCompression[] = "trajectory_compression";  // "none", "rle" or "deflate"
inline constexpr char kMetaCreated[] = "created_utc";
inline constexpr char kMetaSessions[] = "sessions";
inline constexpr char kMetaComplete[] = "complete";  // kTrue once /statistics is written
inline constexpr char kMetaFinished[] = "finished_utc";
inline constexpr char kMetaAttitudeConvention[] = "attitude_convention";
inline constexpr char kMetaMergedFrom[] = "merged_from";
inline constexpr char kMetaMergedShardCount[] = "merged_shard_count";
inline constexpr char kMetaIntegrator[] = "integrator";  // `ppsim run` only
inline constexpr char kMetaStep[] = "step_s";            // `ppsim run` only
// Values of /meta attributes.
inline constexpr char kStudyKind[] = "dispersion study";
inline constexpr char kTrue[] = "true";
inline constexpr char kFalse[] = "false";
inline constexpr char kKeepAll[] = "all";
inline constexpr char kAttitudeConvention[] =
    "quaternion (w,x,y,z) body->global; attitude = (roll about X, pitch about Z, yaw about Y), "
    "R = Ry(yaw) Rz(pitch) Rx(roll); X release heading, Y up, Z = X x Y";

// "trajectories/<run>".
std::string trajectoryGroup(std::size_t run);

// What makes an HDF5 file a study: /meta kind = kStudyKind and these datasets.
const std::vector<const char*>& studyDatasets();

// Every name above as (C++ identifier, value), for tools/write_layout_py; and the run codes.
struct Name {
  const char* identifier;
  const char* value;
};
const std::vector<Name>& allNames();
struct Code {
  const char* identifier;
  RunCode value;
};
const std::vector<Code>& runCodes();

}  // namespace layout

enum class StudyAccess { ReadOnly, ReadWrite };

// Opens the study file at `path` (ReadWrite with the study file's access properties, h5::makeFileAccess)
// and checks it is a ppsim study: an HDF5 file whose /meta kind is "dispersion study" and that holds
// layout::studyDatasets(). Anything else is bad input: ConfigError "<path>: expected a study file (made by
// ppsim mc)<purpose>, found <what it is or lacks>"; `purpose` reads like " to merge" ("" for none).
h5::Handle openStudy(const std::string& path, StudyAccess access, const std::string& purpose = "");

}  // namespace ppsim
