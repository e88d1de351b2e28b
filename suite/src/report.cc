// JUnit XML, summary.json, the HTML summary and the terminal table of a
// suite run (report.h).
#include "simslam/suite/report.h"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "simslam/core/fs.h"

namespace simslam {
namespace {

std::string Xml(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        // Control characters other than tab and newline are not allowed in XML 1.0.
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n') {
          out += ' ';
        } else {
          out += c;
        }
    }
  }
  return out;
}

std::string Num(double v, const char* format = "%.6g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string Change(const MetricResult& m) {
  if (!m.present || !m.verdict.baseline) return "";
  const double b = *m.verdict.baseline;
  if (b == 0.0) return Num(m.value.mean - b, "%+.3g");
  return Num(100.0 * (m.value.mean - b) / std::abs(b), "%+.1f") + " %";
}

std::string Threshold(const MetricCheck& c) {
  std::string t;
  if (c.min) t += ">= " + Num(*c.min);
  if (c.max) t += (t.empty() ? "" : ", ") + std::string("<= ") + Num(*c.max);
  return t.empty() ? "-" : t;
}

// A scenario with a run that failed fails every one of its test cases.
Outcome CaseOutcome(const ScenarioResult& s, const MetricResult& m) {
  return s.status == Outcome::kFailedToRun ? Outcome::kFailedToRun : m.verdict.outcome;
}

struct Counts {
  int tests = 0, failures = 0, errors = 0;
};

Counts CountCases(const ScenarioResult& s) {
  Counts c;
  for (const MetricResult& m : s.metrics) {
    ++c.tests;
    if (CaseOutcome(s, m) == Outcome::kFailedToRun) {
      ++c.errors;
    } else if (IsFailure(m.verdict.outcome)) {
      ++c.failures;
    }
  }
  return c;
}

}  // namespace

std::string JUnitXml(const SuiteResult& result) {
  Counts total;
  std::string body;
  for (const ScenarioResult& s : result.scenarios) {
    const Counts c = CountCases(s);
    total.tests += c.tests;
    total.failures += c.failures;
    total.errors += c.errors;
    const std::string classname = result.name + "." + s.name;
    body += "  <testsuite name=\"" + Xml(classname) + "\" tests=\"" + std::to_string(c.tests) +
            "\" failures=\"" + std::to_string(c.failures) + "\" errors=\"" + std::to_string(c.errors) +
            "\" skipped=\"0\" time=\"" + Num(s.wall_s, "%.3f") + "\">\n";
    body += "    <properties>\n      <property name=\"status\" value=\"" +
            std::string(OutcomeName(s.status)) + "\"/>\n      <property name=\"runs\" value=\"" +
            std::to_string(s.runs.size()) + "\"/>\n";
    if (!s.dataset_key.empty()) {
      body += "      <property name=\"dataset\" value=\"" + Xml(s.dataset_key) + "\"/>\n";
    }
    body += "    </properties>\n";
    const double per_case = s.metrics.empty() ? 0.0 : s.wall_s / static_cast<double>(s.metrics.size());
    for (const MetricResult& m : s.metrics) {
      body += "    <testcase classname=\"" + Xml(classname) + "\" name=\"" + Xml(m.check.key) + "\" time=\"" +
              Num(per_case, "%.3f") + "\"";
      const Outcome o = CaseOutcome(s, m);
      std::string value = m.present
                              ? m.check.key + " = " + Num(m.value.mean) + " (std " + Num(m.value.std) +
                                    ", n " + std::to_string(m.value.n) + "; threshold " + Threshold(m.check) +
                                    (m.verdict.baseline ? "; baseline " + Num(*m.verdict.baseline) : "") + ")"
                              : "";
      if (o == Outcome::kFailedToRun) {
        const std::string why = s.message.empty() ? m.verdict.message : s.message;
        body +=
            ">\n      <error type=\"failed-to-run\" message=\"" + Xml(why) + "\">" + Xml(why) + "</error>\n";
        body += "    </testcase>\n";
      } else if (IsFailure(o)) {
        body += ">\n      <failure type=\"" + std::string(OutcomeName(o)) + "\" message=\"" +
                Xml(m.verdict.message) + "\">" + Xml(value) + "</failure>\n    </testcase>\n";
      } else {
        body += ">\n      <system-out>" + Xml(std::string(OutcomeName(o)) + ": " + value) +
                "</system-out>\n    </testcase>\n";
      }
    }
    body += "  </testsuite>\n";
  }
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"" +
         Xml("simslam suite " + result.name) + "\" tests=\"" + std::to_string(total.tests) +
         "\" failures=\"" + std::to_string(total.failures) + "\" errors=\"" + std::to_string(total.errors) +
         "\" time=\"" + Num(result.wall_s, "%.3f") + "\">\n" + body + "</testsuites>\n";
}

std::string SummaryJson(const SuiteResult& result) {
  nlohmann::ordered_json j;
  j["schema"] = "simslam.suite/1";
  j["suite"] = result.name;
  j["suite_file"] = result.suite_file;
  j["simslam_version"] = SIMSLAM_VERSION;
  j["backend"] = result.backend;
  j["parallel"] = result.parallel;
  j["baseline"] = result.baseline_path.empty() ? nlohmann::ordered_json(nullptr)
                                               : nlohmann::ordered_json(result.baseline_path);
  j["wall_s"] = result.wall_s;
  j["datasets"] = {{"generated", result.datasets_generated}, {"cached", result.datasets_cached}};
  nlohmann::ordered_json counts = {
      {"pass", 0}, {"improved", 0}, {"regressed", 0}, {"failed", 0}, {"failed-to-run", 0}};
  nlohmann::ordered_json scenarios = nlohmann::ordered_json::array();
  for (const ScenarioResult& s : result.scenarios) {
    counts[OutcomeName(s.status)] = counts[OutcomeName(s.status)].get<int>() + 1;
    nlohmann::ordered_json js;
    js["name"] = s.name;
    js["status"] = OutcomeName(s.status);
    js["message"] = s.message;
    js["dataset"] =
        s.dataset_key.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(s.dataset_key);
    js["dataset_generated"] = s.dataset_generated;
    js["in_baseline"] = s.in_baseline;
    js["wall_s"] = s.wall_s;
    nlohmann::ordered_json runs = nlohmann::ordered_json::array();
    for (const RunRecord& r : s.runs) {
      runs.push_back({{"dir", r.dir},
                      {"ok", r.job.ok},
                      {"timed_out", r.job.timed_out},
                      {"exit_status", r.job.exit_status},
                      {"wall_s", r.job.wall_s},
                      {"command_wall_s", r.job.command_wall_s},
                      {"message", r.job.message},
                      {"report", r.report_html.empty() ? nlohmann::ordered_json(nullptr)
                                                       : nlohmann::ordered_json(r.report_html)},
                      {"log", r.log}});
    }
    js["runs"] = std::move(runs);
    nlohmann::ordered_json metrics = nlohmann::ordered_json::array();
    for (const MetricResult& m : s.metrics) {
      nlohmann::ordered_json jm;
      jm["key"] = m.check.key;
      jm["outcome"] = OutcomeName(m.verdict.outcome);
      if (m.present) {
        jm["mean"] = m.value.mean;
        jm["std"] = m.value.std;
        jm["min"] = m.value.min;
        jm["max"] = m.value.max;
        jm["n"] = m.value.n;
      } else {
        jm["mean"] = nullptr;
      }
      jm["threshold"] = {
          {"min", m.check.min ? nlohmann::ordered_json(*m.check.min) : nlohmann::ordered_json(nullptr)},
          {"max", m.check.max ? nlohmann::ordered_json(*m.check.max) : nlohmann::ordered_json(nullptr)}};
      jm["better"] = m.check.better == Better::kLower ? "lower" : "higher";
      jm["baseline"] =
          m.verdict.baseline ? nlohmann::ordered_json(*m.verdict.baseline) : nlohmann::ordered_json(nullptr);
      jm["tolerance"] = {
          {"abs", m.check.tolerance.abs}, {"rel", m.check.tolerance.rel}, {"allowed", m.verdict.allowed}};
      jm["message"] = m.verdict.message;
      metrics.push_back(std::move(jm));
    }
    js["metrics"] = std::move(metrics);
    scenarios.push_back(std::move(js));
  }
  j["counts"] = std::move(counts);
  j["scenarios"] = std::move(scenarios);
  return j.dump(1) + "\n";
}

std::string SummaryHtml(const SuiteResult& result) {
  std::string h =
      "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>simslam suite " + Xml(result.name) +
      "</title>\n<style>body{font-family:sans-serif;margin:1.5em}table{border-collapse:collapse}"
      "td,th{border:1px solid #ccc;padding:3px 8px;text-align:left;vertical-align:top}"
      ".pass{background:#dfd}.improved{background:#cef}.regressed{background:#fcc}.failed{background:#fbb}"
      ".failed-to-run{background:#fc9}.num{text-align:right;font-family:monospace}</style></head><body>\n";
  h += "<h1>simslam suite " + Xml(result.name) + "</h1>\n<p>" + Xml(result.suite_file) + "; simslam " +
       SIMSLAM_VERSION + "; backend " + Xml(result.backend) + " -j " + std::to_string(result.parallel) +
       "; " + Num(result.wall_s, "%.1f") +
       " s; baseline: " + (result.baseline_path.empty() ? std::string("none") : Xml(result.baseline_path)) +
       "</p>\n";
  h += "<table><tr><th>scenario</th><th>status</th><th>metric</th><th>value (mean)</th><th>spread (std, "
       "min..max)</th><th>threshold</th><th>baseline</th><th>change</th><th>outcome</th><th>runs</th></tr>\n";
  for (const ScenarioResult& s : result.scenarios) {
    const size_t rows = std::max<size_t>(1, s.metrics.size());
    std::string links;
    for (const RunRecord& r : s.runs) {
      if (!r.report_html.empty()) links += "<a href=\"" + Xml(r.report_html) + "\">report</a> ";
      links += "<a href=\"" + Xml(r.log) + "\">log</a><br>";
    }
    const std::string head = "<td rowspan=\"" + std::to_string(rows) + "\">" + Xml(s.name) +
                             (s.message.empty() ? "" : "<br><small>" + Xml(s.message) + "</small>") +
                             "</td><td rowspan=\"" + std::to_string(rows) + "\" class=\"" +
                             OutcomeName(s.status) + "\">" + OutcomeName(s.status) + "</td>";
    const std::string tail = "<td rowspan=\"" + std::to_string(rows) + "\">" + links + "</td>";
    if (s.metrics.empty()) h += "<tr>" + head + "<td colspan=\"7\"></td>" + tail + "</tr>\n";
    for (size_t i = 0; i < s.metrics.size(); ++i) {
      const MetricResult& m = s.metrics[i];
      h += "<tr>" + (i == 0 ? head : std::string()) + "<td>" + Xml(m.check.key) + "</td>";
      h += "<td class=\"num\">" + (m.present ? Num(m.value.mean) : std::string("-")) + "</td>";
      h += "<td class=\"num\">" +
           (m.present && m.value.n > 1
                ? Num(m.value.std) + " (" + Num(m.value.min) + ".." + Num(m.value.max) + ")"
                : std::string("-")) +
           "</td>";
      h += "<td>" + Xml(Threshold(m.check)) + "</td>";
      h +=
          "<td class=\"num\">" + (m.verdict.baseline ? Num(*m.verdict.baseline) : std::string("-")) + "</td>";
      h += "<td class=\"num\">" + Xml(Change(m)) + "</td>";
      h += "<td class=\"" + std::string(OutcomeName(m.verdict.outcome)) + "\">" +
           OutcomeName(m.verdict.outcome) + "</td>";
      h += (i == 0 ? tail : std::string()) + "</tr>\n";
    }
  }
  h += "</table>\n</body></html>\n";
  return h;
}

std::string SummaryText(const SuiteResult& result) {
  std::string t;
  for (const ScenarioResult& s : result.scenarios) {
    t += s.name + ": " + OutcomeName(s.status);
    if (!s.message.empty()) t += " (" + s.message + ")";
    t += "\n";
    for (const MetricResult& m : s.metrics) {
      t += "  " + m.check.key + " = " + (m.present ? Num(m.value.mean) : std::string("-"));
      if (m.present && m.value.n > 1) t += " ± " + Num(m.value.std);
      t += "  [" + Threshold(m.check) + "]";
      if (m.verdict.baseline) t += "  baseline " + Num(*m.verdict.baseline) + " (" + Change(m) + ")";
      t += "  " + std::string(OutcomeName(m.verdict.outcome)) + "\n";
    }
  }
  int bad = 0;
  for (const ScenarioResult& s : result.scenarios) bad += IsFailure(s.status) ? 1 : 0;
  t += "suite " + result.name + ": " + std::to_string(result.scenarios.size() - bad) + " of " +
       std::to_string(result.scenarios.size()) + " scenario(s) passed in " + Num(result.wall_s, "%.1f") +
       " s\n";
  return t;
}

void WriteSuiteReports(const SuiteResult& result) {
  WriteFileAtomic(result.out_dir + "/junit.xml", JUnitXml(result));
  WriteFileAtomic(result.out_dir + "/summary.json", SummaryJson(result));
  WriteFileAtomic(result.out_dir + "/index.html", SummaryHtml(result));
}

}  // namespace simslam
