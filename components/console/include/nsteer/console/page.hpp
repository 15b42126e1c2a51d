// The page as served at GET /: index.html is a template, filled in per request, so that the
// first paint needs nothing but this one response (the stylesheet inline, the newest frame as a
// data: URL). On this project's 2-core test machine the browser's renderer got a core for about
// a tenth of the time it was runnable while the simulated system ran: every further request
// the first frame waited for (stylesheet, image) cost it a round of main-thread tasks
// (README.md, "The first live frame").
//
// Fields are {{name}}, filled from a map; a field without a value is an error, so a
// template and its server cannot drift apart silently.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <string_view>

namespace nsteer::console {

using PageValues = std::map<std::string, std::string, std::less<>>;

// `html` with every {{name}} replaced by values[name] (the values are not scanned again).
// Throws std::invalid_argument naming the first field without a value, or an unclosed "{{".
std::string fill_template(std::string_view html, const PageValues& values);

// RFC 4648 base64 with padding.
std::string base64(std::string_view bytes);

// A Content-Security-Policy nonce: 128 bits from the operating system's entropy source
// (std::random_device), base64. A security token, unpredictable by design: the project's
// seeded randomness is for simulations and tests, and no test depends on a nonce's value.
std::string csp_nonce();

}  // namespace nsteer::console
