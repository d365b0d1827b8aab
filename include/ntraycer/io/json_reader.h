#pragma once
/// Helpers for reading a JSON document with precise messages: a JSON pointer -> source offset
/// map, collected diagnostics, and an object reader that reports unknown keys with the closest
/// valid key (like pbrt's ReportUnused and Tungsten's fetchers).
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include "ntraycer/core/math.h"
#include "ntraycer/core/names.h"

namespace ntraycer {

using Json = nlohmann::json;

/// Levenshtein edit distance.
size_t edit_distance(const std::string& a, const std::string& b);
/// The candidate closest to `word` if it is plausibly a typo of it, else "".
std::string closest_match(const std::string& word, const std::vector<std::string>& candidates);

/// How deep arrays and objects may nest in any JSON ntraycer reads. Parsers and the code that
/// walks or frees a document recurse once per level; a file nested 100,000 levels deep would
/// overflow the stack.
inline constexpr int kMaxJsonDepth = 256;
/// What a JSON text holds, counted without parsing it: enough to estimate the memory a parsed
/// document takes before parsing it.
struct JsonShape {
    double values = 0;  ///< every value (scalars, strings, arrays, objects)
    double arrays = 0, objects = 0;
    double members = 0;            ///< object members (key + value)
    double strings = 0;            ///< string values
    double long_string_bytes = 0;  ///< bytes of strings and keys too long for inline storage
    double text_bytes = 0;         ///< the text's size
    /// Upper estimate of the bytes the parsed document and the parse take (nlohmann::json).
    double dom_bytes() const;
};
/// Counts a JSON text's values and checks its nesting (as check_json_depth) in one pass that
/// allocates only a stack of the open containers; runs on any text, valid JSON or not.
JsonShape scan_json(const char* text, size_t size, const std::string& file,
                    int max_depth = kMaxJsonDepth);
/// Throws IoError if the document's estimated memory (shape.dom_bytes()) is over the input
/// limit (input_file.h: --max-memory), with the counts in the message.
void check_json_memory(const JsonShape& shape, const std::string& file);

/// Throws SceneError ("file:line:col: JSON nested more than 256 levels deep") if the text's
/// arrays and objects nest deeper than max_depth. Counts brackets outside strings only, so it
/// runs on any text, valid JSON or not, before a parser sees it.
void check_json_depth(const char* text, size_t size, const std::string& file,
                      int max_depth = kMaxJsonDepth);

/// Source text, pointer positions and the problems found so far.
class JsonContext {
public:
    /// Parses text, which must outlive the context (throws SceneError with line:col and the
    /// offending line on a syntax error).
    JsonContext(const std::string& text, std::string file);
    /// The parsed document.
    const Json& root() const { return root_; }
    /// Records a problem at a JSON pointer (at its key instead of its value if at_key).
    void error(const std::string& pointer, const std::string& what, bool at_key = false);
    /// Records a warning at a JSON pointer.
    void warning(const std::string& pointer, const std::string& what);
    /// Throws SceneError listing every recorded error, if any.
    void throw_if_errors() const;
    /// Recorded warnings, formatted.
    const std::vector<std::string>& warnings() const { return warnings_; }
    /// Number of errors so far.
    size_t error_count() const { return errors_.size(); }
    /// "file:line:col: pointer" for a JSON pointer (nearest recorded ancestor if unknown).
    std::string where(const std::string& pointer, bool at_key = false) const;

private:
    const std::string& text_;
    std::string file_;
    Json root_;
    mutable std::unordered_map<std::string, size_t> offsets_;
    mutable std::unordered_map<std::string, size_t> key_offsets_;
    mutable bool scanned_ = false;
    std::vector<std::string> errors_;
    std::vector<std::string> warnings_;
};

/// Numeric constraints for a value.
struct Range {
    double min = -1e30, max = 1e30;           ///< bounds
    bool min_open = false, max_open = false;  ///< exclusive bounds
    bool integer = false;                     ///< must be an integer
    /// Whether describe() states the bound: bounds of 1e29 or more in magnitude (the defaults,
    /// +-1e30) are left unsaid.
    bool states_min() const { return min > -1e29; }
    bool states_max() const { return max < 1e29; }
    /// Describes the constraint, e.g. "a number > 0".
    std::string describe() const;
    /// The constraint for a value x that failed it: describe(), and for an x past a bound that
    /// describe() leaves unsaid, that bound as well ("a number of magnitude at most 1e+30":
    /// "expected a number, found 3e+38" would read as a contradiction).
    std::string describe_failed(double x) const;
};

/// Reads one JSON object, remembering which keys were asked for; finish() reports the rest.
class ObjectReader {
public:
    /// Reader for `value` at `pointer`; records an error if it is not an object.
    ObjectReader(JsonContext& ctx, const Json& value, std::string pointer);
    /// True if the value was an object.
    bool ok() const { return obj_ != nullptr; }
    /// True if the key is present (and marks it as known).
    bool has(const std::string& key);
    /// The raw value of a key, or nullptr (marks it as known).
    const Json* get(const std::string& key);
    /// Pointer of a key.
    std::string ptr(const std::string& key) const;
    /// Declares a key valid without reading it.
    void allow(const std::string& key) { known_.insert(key); }

    /// A number in range; `def` when absent (error if absent and required).
    double number(const std::string& key, double def, const Range& r, bool required = false);
    /// A boolean.
    bool boolean(const std::string& key, bool def);
    /// A string, required unless def is given.
    std::string string(const std::string& key,
                       const std::optional<std::string>& def = std::nullopt);
    /// One of the choices (error lists them); required unless def is given.
    std::string choice(const std::string& key, const std::vector<std::string>& choices,
                       const std::optional<std::string>& def = std::nullopt);
    /// One of the names of enumeration E (its NameTable, core/names.h); def when absent.
    template <typename E>
    E choice_of(const std::string& key, E def) {
        const std::string name = choice(key, names_of<E>().names(), std::string(name_of(def)));
        return parse_name<E>(name).value_or(def);
    }
    /// Three numbers in range.
    Vec3 vec3(const std::string& key, Vec3 def, const Range& r = {}, bool required = false);
    /// Reports keys that were present but never asked for.
    void finish();

    JsonContext& ctx;  ///< context for further reads

private:
    const Json* obj_ = nullptr;
    std::string pointer_;
    std::set<std::string> known_;
};

/// Reads a value as three numbers in range at pointer p (reports problems to ctx).
Vec3 read_vec3(JsonContext& ctx, const Json& v, const std::string& p, Vec3 def, const Range& r);
/// Reads a value as a number in range at pointer p.
double read_number(JsonContext& ctx, const Json& v, const std::string& p, double def,
                   const Range& r);
/// JSON type name of a value for messages ("a string", "an array", ...).
std::string json_kind(const Json& v);

}  // namespace ntraycer
