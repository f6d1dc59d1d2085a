// Times and durations as planners write them: ISO 8601 UTC instants ("2027-03-01",
// "2027-03-01T06:00:00Z") and durations with a unit ("180d", "26w", "2y"; also "h", "s").
// Inside, times are microseconds since the Unix epoch (the runtime's utime) and durations
// seconds.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace ts::planning {

constexpr double kDay_s = 86400.0;
constexpr double kWeek_s = 7.0 * kDay_s;
constexpr double kYear_s = 365.25 * kDay_s;  // Julian year: the unit of "2y" and of MGT/year
constexpr double kMonth_s = kYear_s / 12.0;

// "180d" -> seconds. Empty string on success, else why not (the caller names the option).
std::string parse_duration(std::string_view text, double& seconds);
// "2027-03-01T06:00:00Z" (or a date alone, midnight UTC) -> utime.
std::string parse_time(std::string_view text, std::int64_t& utime);
// utime -> "2027-03-01T06:00:00Z"; a negative utime (never) -> "".
std::string iso_utc(std::int64_t utime);
std::string iso_date(std::int64_t utime);  // "2027-03-01"
std::int64_t now_utime();

}  // namespace ts::planning
