// tracksettle-plan: maintenance planning queries on the runtime's database (read-only, safe
// while the daemon runs). See tools/plan/README.md. Exit codes: 0 answered, 2 usage error or
// unusable database (the message names the argument), 1 other failure.
#include <CLI/CLI.hpp>

#include "cli_parse.hpp"

#include <iostream>

#include "commands.hpp"

int main(int argc, char** argv) {
  using namespace ts::plan;
  std::ios::sync_with_stdio(false);  // 100,000-row answers: no stdio call per field
  CLI::App app{"tracksettle-plan: which segments reach their limit, and when; tamping plans; what-ifs.\n"
               "Reads the runtime's SQLite database read-only (never blocks the daemon)."};
  app.require_subcommand(1, 1);
  app.fallthrough();
  Context c;
  std::string format = "table";
  app.add_option("--db", c.db_path, "the runtime's database (default: the one in --config)");
  app.add_option("--config", c.config_path, "runtime.toml: database, model settings, LCM url and channels")
      ->check(CLI::ExistingFile);
  app.add_option("--format", format, "table, csv or json")->check(CLI::IsMember({"table", "csv", "json"}));
  app.add_option("--now", c.now_text, "planning time, ISO 8601 UTC (default: the newest count in the database)");
  const auto bands = CLI::IsMember({"p10", "p50", "p90"});

  DueArgs due;
  auto* d = app.add_subcommand("due", "segments reaching their limit within a horizon, by P50 date");
  d->add_option("--within", due.within, "horizon: d, w or y (default 180d)");
  d->add_option("--limit-mm", due.limit_mm, "limit to use instead of each segment's limit_mm");
  d->add_option("--line", due.line, "only this line");
  d->add_option("--by", due.by, "curve whose date must fall in the horizon: p10, p50 (default), p90")->check(bands);

  std::string segment_id;
  auto* s = app.add_subcommand("segment", "one segment: state, maintenance history, forecast");
  s->add_option("ID", segment_id, "segment_id")->required();

  WhatifArgs wi;
  auto* w = app.add_subcommand("whatif", "every segment's time to limit under changed traffic");
  w->add_option("--traffic-factor", wi.traffic_factor, "multiplies the traffic (axles per day)");
  w->add_option("--axle-load", wi.axle_load, "loaded axle load, e.g. 32t (bins above half the heaviest scale to it)");
  w->add_option("--speed", wi.speed_kmh, "line speed, km/h (dynamic factor, Eisenmann)");
  w->add_option("--speed-now", wi.speed_now_kmh, "today's speed, km/h (default 80)");
  w->add_option("--line", wi.line, "only this line");
  w->add_option("--by", wi.by, "curve: p10, p50 (default), p90")->check(bands);

  ScheduleArgs sc;
  auto* p = app.add_subcommand("schedule", "tamping plan for a capacity, earliest due first");
  p->add_option("--crews", sc.crews, "tamping crews")->required();
  p->add_option("--per-week", sc.per_week, "possessions a crew works a week")->required();
  p->add_option("--horizon", sc.horizon, "plan length: d, w or y (default 2y)");
  p->add_option("--possession-m", sc.possession_m, "longest stretch one possession tamps, m (default 1000)");
  p->add_option("--line", sc.line, "only this line");
  p->add_option("--by", sc.by, "deadline curve: p10 (default, earliest), p50, p90")->check(bands);

  TampedArgs tp;
  auto* t = app.add_subcommand("tamped", "publish maintenance_event_t so the runtime resets a segment");
  t->add_option("ID", tp.segment, "segment_id")->required();
  t->add_option("--time", tp.time, "when, ISO 8601 UTC (default now)");
  t->add_option("--kind", tp.kind, "tamping (default) or renewal")->check(CLI::IsMember({"tamping", "renewal"}));
  t->add_option("--url", tp.url, "LCM url (default: the config's lcm_url, else udpm://239.255.76.67:7667?ttl=0)");
  t->add_option("--channel", tp.channel, "channel (default: the config's, else TRACK_MAINTENANCE)");
  t->add_option("--key-file", tp.key_file, "sign with a key from this key file (mode 0600; default: the config's "
                                           "security.key_file when --key-id is given)");
  t->add_option("--key-id", tp.key_id, "the key to sign with (the runtime must hold it)");

  // CLI11 reports a misspelt subcommand only as "a subcommand is required": name it.
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--db" || a == "--config" || a == "--format" || a == "--now") {
      ++i;
      continue;
    }
    if (a.rfind("-", 0) == 0) continue;
    const auto subs = app.get_subcommands([&](const CLI::App* x) { return x->get_name() == a; });
    if (subs.empty()) {
      std::cerr << "tracksettle-plan: error: unknown subcommand \"" << a
                << "\" (due, segment, whatif, schedule, tamped; see --help)\n";
      return 2;
    }
    break;
  }
  if (const auto rc = ts::planning::parse_or_exit(app, argc, argv)) return *rc;
  c.format = format == "csv" ? ts::planning::Format::Csv : format == "json" ? ts::planning::Format::Json
                                                                             : ts::planning::Format::Table;
  try {
    if (d->parsed()) run_due(c, due, std::cout);
    else if (s->parsed()) run_segment(c, segment_id, std::cout);
    else if (w->parsed()) run_whatif(c, wi, std::cout);
    else if (p->parsed()) run_schedule(c, sc, std::cout);
    else run_tamped(c, tp, std::cout);
  } catch (const UsageError& e) {
    std::cerr << "tracksettle-plan: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "tracksettle-plan: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
