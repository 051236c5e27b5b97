// The dispersion driver as `ppsim mc` runs it: with the app's finish step, the statistics of analysis/
// (app/main.cpp hands the same to runStudy and mergeShards), the result kept where the test asks.
#pragma once
#include "analysis/study_statistics.hpp"
#include "montecarlo/study_file.hpp"

namespace ppsim::test {

inline StudyFinishStep statisticsStep(analysis::StudyStatistics* keep = nullptr) {
  return [keep](hid_t file, const SampleStore* samples) {
    analysis::StudyStatistics s = analysis::writeStudyStatistics(file, samples);
    if (keep) *keep = s;
  };
}

}  // namespace ppsim::test
