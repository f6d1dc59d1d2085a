#include "timefmt.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>

namespace ts::planning {

std::string parse_duration(std::string_view text, double& seconds) {
  if (text.empty()) return "empty duration";
  const char unit = text.back();
  double scale = 0.0;
  switch (unit) {
    case 's': scale = 1.0; break;
    case 'h': scale = 3600.0; break;
    case 'd': scale = kDay_s; break;
    case 'w': scale = kWeek_s; break;
    case 'y': scale = kYear_s; break;
    default: return "\"" + std::string(text) + "\": expected a number with a unit d, w or y (e.g. 180d, 26w, 2y)";
  }
  const std::string number(text.substr(0, text.size() - 1));
  char* end = nullptr;
  const double v = std::strtod(number.c_str(), &end);
  if (number.empty() || end != number.c_str() + number.size() || !std::isfinite(v) || v < 0.0) {
    return "\"" + std::string(text) + "\": expected a non-negative number before the unit";
  }
  seconds = v * scale;
  return {};
}

std::string parse_time(std::string_view text, std::int64_t& utime) {
  int y = 0, mo = 0, d = 0, h = 0, mi = 0, s = 0;
  const std::string t(text);
  char tail[8] = {0};
  int n = 0;
  bool ok = false;
  if (t.size() == 10) {
    ok = std::sscanf(t.c_str(), "%4d-%2d-%2d%n", &y, &mo, &d, &n) == 3 && n == 10;
  } else {
    ok = std::sscanf(t.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d%1[Z]%n", &y, &mo, &d, &h, &mi, &s, tail, &n) == 7 &&
         n == static_cast<int>(t.size());
  }
  if (!ok || mo < 1 || mo > 12 || d < 1 || d > 31 || h > 23 || mi > 59 || s > 60 || y < 1970) {
    return "\"" + t + "\": expected an ISO 8601 UTC time such as 2027-03-01 or 2027-03-01T06:00:00Z";
  }
  std::tm tm{};
  tm.tm_year = y - 1900;
  tm.tm_mon = mo - 1;
  tm.tm_mday = d;
  tm.tm_hour = h;
  tm.tm_min = mi;
  tm.tm_sec = s;
  const std::time_t secs = timegm(&tm);
  std::tm back{};
  gmtime_r(&secs, &back);
  if (back.tm_mday != d) return "\"" + t + "\": no such day";
  utime = static_cast<std::int64_t>(secs) * 1000000LL;
  return {};
}

namespace {
std::string format(std::int64_t utime, const char* fmt) {
  if (utime < 0) return {};
  const std::time_t secs = static_cast<std::time_t>(utime / 1000000LL);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, fmt, &tm);
  return buf;
}
}  // namespace

std::string iso_utc(std::int64_t utime) { return format(utime, "%Y-%m-%dT%H:%M:%SZ"); }
std::string iso_date(std::int64_t utime) { return format(utime, "%Y-%m-%d"); }

std::int64_t now_utime() {
  using namespace std::chrono;
  return duration_cast<microseconds>(system_clock::now().time_since_epoch()).count();
}

}  // namespace ts::planning
