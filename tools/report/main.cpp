// tracksettle-report: writes the line report (one self-contained HTML file) from the runtime's
// database, read-only. Exit codes: 0 written, 2 usage error or unusable database (named),
// 1 other failure (e.g. the output cannot be written).
#include <CLI/CLI.hpp>

#include "cli_parse.hpp"

#include <filesystem>
#include <fstream>
#include <iostream>

#include "config.hpp"
#include "report.hpp"
#include "timefmt.hpp"

int main(int argc, char** argv) {
  CLI::App app{"tracksettle-report: the line report (self-contained HTML: settlement along each line against its\n"
               "limits, the due list, forecasts with bands, traffic, maintenance, calibration provenance)."};
  std::string db, out, config, now_text, within = "180d", line;
  int forecasts = 12;
  app.add_option("--db", db, "the runtime's database (default: the one in --config)");
  app.add_option("--config", config, "runtime.toml (database and model settings)")->check(CLI::ExistingFile);
  app.add_option("--out", out, "the HTML file to write")->required();
  app.add_option("--now", now_text, "report time, ISO 8601 UTC (default: the newest count in the database)");
  app.add_option("--within", within, "due list horizon: d, w or y (default 180d)");
  app.add_option("--line", line, "only this line");
  app.add_option("--forecasts", forecasts, "forecast charts, earliest due first (default 12)")->check(CLI::Range(0, 500));
  if (const auto rc = ts::planning::parse_or_exit(app, argc, argv)) return *rc;
  auto usage = [](const std::string& m) {
    std::cerr << "tracksettle-report: error: " << m << "\n";
    return 2;
  };
  ts::runtime::RuntimeConfig cfg;
  if (!config.empty()) {
    try {
      cfg = ts::runtime::load_runtime_config(config);
    } catch (const std::exception& e) {
      return usage(std::string("--config: ") + e.what());
    }
    if (db.empty()) db = cfg.database;
  }
  if (db.empty()) return usage("--db: no database given");
  ts::report::ReportInput in;
  in.db_path = db;
  in.max_forecasts = forecasts;
  if (const std::string e = ts::planning::parse_duration(within, in.within_s); !e.empty()) return usage("--within: " + e);
  try {
    ts::planning::LineDb d(db);
    in.segments = d.segments({line, "", true});
    in.calibrations = d.calibrations();
    in.maintenance = d.maintenance("", 20);
    in.measurements = d.measurements("");
    in.now = d.newest_utime();
    if (!now_text.empty()) {
      if (const std::string e = ts::planning::parse_time(now_text, in.now); !e.empty()) return usage("--now: " + e);
    } else if (in.now <= 0) {
      in.now = ts::planning::now_utime();
    }
    if (in.calibrations.empty()) return usage("--db: " + db + ": no calibration in table `calibration`");
    if (in.segments.empty()) {
      return usage(line.empty() ? "--db: " + db + ": no segments in table `segments`" : "--line: no segments on line \"" + line + "\" in " + db);
    }
    const ts::planning::Forecaster f(in.calibrations, cfg.model);
    // Written next to the target and renamed: a reader never sees half a report.
    const std::string tmp = out + ".tmp";
    {
      std::ofstream o(tmp);
      if (!o) {
        std::cerr << "tracksettle-report: --out " << out << ": cannot write\n";
        return 1;
      }
      ts::report::write_report(in, f, o);
      if (!o.flush()) {
        std::cerr << "tracksettle-report: --out " << out << ": write failed\n";
        return 1;
      }
    }
    std::filesystem::rename(tmp, out);
    // d's bins pool backs in.segments: both go out of scope here together.
  } catch (const ts::planning::DbError& e) {
    return usage(std::string("--db: ") + e.what());
  } catch (const std::exception& e) {
    std::cerr << "tracksettle-report: " << e.what() << "\n";
    return 1;
  }
  std::cout << "report: " << out << "\n";
  return 0;
}
