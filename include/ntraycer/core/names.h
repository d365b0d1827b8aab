#pragma once
/// Names of enumerations as written in scene files, on the command line and in messages: one
/// table per enumeration, next to the enumeration, read by every place that parses or prints
/// it. A table lists every value once, in the order messages list the choices.
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace ntraycer {

/// The names of the N values of enumeration E.
template <typename E, size_t N>
struct NameTable {
    std::array<std::pair<E, std::string_view>, N> entries;  ///< value and its name

    /// The name of e (every value of E is in the table).
    constexpr std::string_view name(E e) const {
        for (const auto& [v, n] : entries)
            if (v == e) return n;
        return "?";
    }
    /// The value named s, if any.
    constexpr std::optional<E> parse(std::string_view s) const {
        for (const auto& [v, n] : entries)
            if (n == s) return v;
        return std::nullopt;
    }
    /// Every name, in table order.
    std::vector<std::string> names() const {
        std::vector<std::string> out;
        for (const auto& e : entries) out.emplace_back(e.second);
        return out;
    }
    /// The names joined by ", ", for messages ("bsdf, nee, mis").
    std::string list() const {
        std::string out;
        for (const auto& e : entries) out += (out.empty() ? "" : ", ") + std::string(e.second);
        return out;
    }
};

/// The table of an enumeration, found by argument-dependent lookup of `name_table(E{})`, which
/// each enumeration's header defines.
template <typename E>
constexpr const auto& names_of() {
    return name_table(E{});
}

/// The name of e.
template <typename E>
constexpr const char* name_of(E e) {
    return name_table(E{}).name(e).data();
}

/// The value named s, if any.
template <typename E>
constexpr std::optional<E> parse_name(std::string_view s) {
    return name_table(E{}).parse(s);
}

}  // namespace ntraycer
