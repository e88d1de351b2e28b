// The suite's reports: JUnit XML (what Jenkins, GitLab and the GitHub
// test-report actions read), summary.json, a self-contained HTML summary,
// and the table printed at the end of a run.
#pragma once

#include <string>

#include "simslam/suite/run_suite.h"

namespace simslam {

// <testsuites> with one <testsuite> per scenario and one <testcase> per
// metric (classname "SUITE.SCENARIO", name the metric key); <failure> for a
// threshold failure or a regression, <error> when the scenario failed to run.
std::string JUnitXml(const SuiteResult& result);
// Schema "simslam.suite/1" (docs/suite.md).
std::string SummaryJson(const SuiteResult& result);
// One page: the scenario table, each metric against its threshold and
// baseline (the change in %), links to every run's report.html and log.
std::string SummaryHtml(const SuiteResult& result);
// Plain-text table for the terminal.
std::string SummaryText(const SuiteResult& result);

// Writes junit.xml, summary.json and index.html into result.out_dir (atomically).
void WriteSuiteReports(const SuiteResult& result);

}  // namespace simslam
