#include <nsteer/console/page.hpp>

#include <array>
#include <cstdint>
#include <random>
#include <stdexcept>

namespace nsteer::console {

std::string fill_template(std::string_view html, const PageValues& values) {
  std::string out;
  out.reserve(html.size());
  std::size_t at = 0;
  while (at < html.size()) {
    const auto open = html.find("{{", at);
    if (open == std::string_view::npos) {
      out.append(html.substr(at));
      break;
    }
    const auto close = html.find("}}", open + 2);
    if (close == std::string_view::npos) {
      throw std::invalid_argument("page template: \"{{\" without \"}}\" at byte " + std::to_string(open));
    }
    const std::string_view name = html.substr(open + 2, close - open - 2);
    const auto value = values.find(name);
    if (value == values.end()) {
      throw std::invalid_argument("page template: no value for {{" + std::string(name) + "}}");
    }
    out.append(html.substr(at, open - at));
    out.append(value->second);
    at = close + 2;
  }
  return out;
}

std::string base64(std::string_view bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= bytes.size(); i += 3) {
    const std::uint32_t v = (std::uint32_t{static_cast<unsigned char>(bytes[i])} << 16) |
                            (std::uint32_t{static_cast<unsigned char>(bytes[i + 1])} << 8) |
                            std::uint32_t{static_cast<unsigned char>(bytes[i + 2])};
    for (int shift = 18; shift >= 0; shift -= 6) out.push_back(kAlphabet[(v >> shift) & 63]);
  }
  const std::size_t rest = bytes.size() - i;
  if (rest > 0) {
    std::uint32_t v = std::uint32_t{static_cast<unsigned char>(bytes[i])} << 16;
    if (rest == 2) v |= std::uint32_t{static_cast<unsigned char>(bytes[i + 1])} << 8;
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(rest == 2 ? kAlphabet[(v >> 6) & 63] : '=');
    out.push_back('=');
  }
  return out;
}

std::string csp_nonce() {
  std::random_device entropy;
  std::array<char, 16> bits{};
  for (std::size_t i = 0; i < bits.size(); i += 4) {
    const std::uint32_t word = entropy();
    for (std::size_t k = 0; k < 4; ++k) bits[i + k] = static_cast<char>((word >> (8 * k)) & 0xFF);
  }
  return base64(std::string_view(bits.data(), bits.size()));
}

}  // namespace nsteer::console
