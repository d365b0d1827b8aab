#include "ntraycer/io/json_reader.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

#include "ntraycer/core/error.h"
#include "ntraycer/io/input_file.h"

namespace ntraycer {

size_t edit_distance(const std::string& a, const std::string& b) {
    std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
        cur[0] = i;
        for (size_t j = 1; j <= b.size(); ++j) {
            size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
            cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
        }
        std::swap(prev, cur);
    }
    return prev[b.size()];
}

std::string closest_match(const std::string& word, const std::vector<std::string>& candidates) {
    std::string best;
    size_t best_d = std::max<size_t>(2, word.size() / 3) + 1;
    for (const auto& c : candidates) {
        size_t d = edit_distance(word, c);
        if (d < best_d) {
            best_d = d;
            best = c;
        }
    }
    return best;
}

namespace {

std::string escape_pointer_token(const std::string& s) {
    std::string r;
    for (char c : s) {
        if (c == '~')
            r += "~0";
        else if (c == '/')
            r += "~1";
        else
            r += c;
    }
    return r;
}

/// Records the byte offset of every value by JSON pointer. Runs on text nlohmann already
/// accepted, so it only needs to find token boundaries.
class OffsetScanner {
public:
    OffsetScanner(const std::string& s, std::unordered_map<std::string, size_t>& out,
                  std::unordered_map<std::string, size_t>& keys)
        : s_(s), out_(out), keys_(keys) {}
    void run() { value("", 0); }

private:
    void ws() {
        while (i_ < s_.size() && std::strchr(" \t\r\n", s_[i_]) && s_[i_] != '\0') ++i_;
    }
    void skip_string() {
        ++i_;  // opening quote
        while (i_ < s_.size() && s_[i_] != '"') i_ += (s_[i_] == '\\') ? 2 : 1;
        ++i_;
    }
    char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
    void value(const std::string& ptr, int depth) {
        ws();
        if (i_ >= s_.size()) return;
        if (depth < 200) out_.emplace(ptr, i_);
        char c = s_[i_];
        if (c == '{') {
            ++i_;
            ws();
            if (peek() == '}') {
                ++i_;
                return;
            }
            for (;;) {
                ws();
                size_t ks = i_;
                skip_string();
                std::string key;
                try {
                    key = Json::parse(s_.substr(ks, i_ - ks)).get<std::string>();
                } catch (...) {
                    key = s_.substr(ks + 1, i_ - ks - 2);
                }
                ws();
                ++i_;  // ':'
                if (depth < 200) keys_.emplace(ptr + "/" + escape_pointer_token(key), ks);
                value(ptr + "/" + escape_pointer_token(key), depth + 1);
                ws();
                if (peek() == ',') {
                    ++i_;
                    continue;
                }
                ++i_;  // '}'
                return;
            }
        } else if (c == '[') {
            ++i_;
            ws();
            if (peek() == ']') {
                ++i_;
                return;
            }
            for (size_t k = 0;; ++k) {
                value(ptr + "/" + std::to_string(k), depth + 1);
                ws();
                if (peek() == ',') {
                    ++i_;
                    continue;
                }
                ++i_;  // ']'
                return;
            }
        } else if (c == '"') {
            skip_string();
        } else {
            while (i_ < s_.size() && !std::strchr(",]} \t\r\n", s_[i_])) ++i_;
        }
    }
    const std::string& s_;
    std::unordered_map<std::string, size_t>& out_;
    std::unordered_map<std::string, size_t>& keys_;
    size_t i_ = 0;
};

void line_col(const std::string& text, size_t offset, size_t& line, size_t& col,
              size_t& line_start) {
    line = 1;
    line_start = 0;
    offset = std::min(offset, text.size());
    for (size_t i = 0; i < offset; ++i)
        if (text[i] == '\n') {
            ++line;
            line_start = i + 1;
        }
    col = offset - line_start + 1;
}

}  // namespace

JsonShape scan_json(const char* text, size_t size, const std::string& file, int max_depth) {
    JsonShape shape;
    shape.text_bytes = double(size);
    std::vector<char> open;  // the containers the scan is in: '[' or '{'
    bool in_string = false, in_scalar = false;
    bool expect_key = false;  // after '{' or an object's ',': the next string is a key
    size_t string_start = 0;
    auto value_starts = [&] {
        shape.values += 1;
        if (!open.empty() && open.back() == '{') shape.members += 1;
    };
    for (size_t i = 0; i < size; ++i) {
        const char c = text[i];
        if (in_string) {
            if (c == '\\') {
                ++i;
            } else if (c == '"') {
                in_string = false;
                if (i - string_start > 15) shape.long_string_bytes += double(i - string_start);
            }
            continue;
        }
        const bool delimiter = c == ',' || c == ':' || c == '[' || c == ']' || c == '{' ||
                               c == '}' || c == '"' || c == ' ' || c == '\t' || c == '\n' ||
                               c == '\r';
        if (in_scalar && delimiter) in_scalar = false;
        if (c == '"') {
            in_string = true;
            string_start = i;
            if (expect_key) {
                expect_key = false;  // a key: counted with its member when the value starts
            } else {
                value_starts();
                shape.strings += 1;
            }
        } else if (c == ',') {
            expect_key = !open.empty() && open.back() == '{';
        } else if (c == '[' || c == '{') {
            value_starts();
            (c == '[' ? shape.arrays : shape.objects) += 1;
            open.push_back(c);
            expect_key = c == '{';
            if (int(open.size()) > max_depth) {
                size_t line, col, ls;
                line_col(std::string(text, i), i, line, col, ls);
                throw SceneError(file + ":" + std::to_string(line) + ":" + std::to_string(col) +
                                 ": JSON nested more than " + std::to_string(max_depth) +
                                 " levels deep (arrays and objects within each other); no "
                                 "scene or glTF file needs so many");
            }
        } else if (c == ']' || c == '}') {
            if (!open.empty()) open.pop_back();
            expect_key = false;
        } else if (!delimiter && !in_scalar) {
            in_scalar = true;  // a number, true, false or null
            value_starts();
        }
    }
    return shape;
}

double JsonShape::dom_bytes() const {
    // nlohmann::json on 64-bit glibc: a value is 16 bytes (arrays keep up to twice their size
    // while they grow); an array's vector 24 bytes (and its first block) and an object's std::map
    // 48 on the heap, a member's map node 80 (tree links, key string, value), a string 32, each
    // heap block with 16 bytes of malloc overhead; keys and strings over 15 bytes hold their text.
    // The text is held twice: as read, and the parser's input buffer.
    return values * 32 + arrays * 48 + objects * 64 + members * 96 + strings * 48 +
           long_string_bytes + 2 * text_bytes;
}

void check_json_depth(const char* text, size_t size, const std::string& file, int max_depth) {
    scan_json(text, size, file, max_depth);
}

void check_json_memory(const JsonShape& shape, const std::string& file) {
    const double need = shape.dom_bytes(), limit = input_byte_limit();
    if (need <= limit) return;
    char msg[512];
    std::snprintf(msg, sizeof msg,
                  ": parsing needs an estimated %.2f GiB (%.4g values: %.4g arrays, %.4g objects "
                  "with %.4g members, %.4g strings), over the memory limit of %.2f GiB "
                  "(--max-memory; default 90%% of this machine's memory)",
                  need / (1 << 30), shape.values, shape.arrays, shape.objects, shape.members,
                  shape.strings, limit / (1 << 30));
    throw IoError(file + msg);
}

JsonContext::JsonContext(const std::string& text, std::string file)
    : text_(text), file_(std::move(file)) {
    const JsonShape shape = scan_json(text_.data(), text_.size(), file_);
    check_json_memory(shape, file_);
    size_t offset = 0;
    std::string what;
    try {
        root_ = Json::parse(text_);
    } catch (const Json::parse_error& e) {
        offset = e.byte > 0 ? e.byte - 1 : 0;
        what = e.what();
        auto p = what.find(": ", what.find("column"));
        if (p != std::string::npos) what = what.substr(p + 2);
    } catch (const Json::out_of_range& e) {
        // Numbers too large for a double: nlohmann names the token but not its place.
        what = e.what();
        auto q1 = what.find('\''), q2 = what.rfind('\'');
        std::string token =
            q1 != std::string::npos && q2 > q1 ? what.substr(q1 + 1, q2 - q1 - 1) : "";
        offset = token.empty() ? 0 : std::min(text_.find(token), text_.size());
        what = "number " + token + " is out of range (larger than any finite double)";
    }
    if (!what.empty()) {
        size_t line, col, ls;
        line_col(text_, offset, line, col, ls);
        size_t le = text_.find('\n', ls);
        std::string src = text_.substr(ls, (le == std::string::npos ? text_.size() : le) - ls);
        std::ostringstream os;
        os << file_ << ":" << line << ":" << col << ": JSON syntax error: " << what << "\n"
           << "  " << line << " | " << src << "\n"
           << "  " << std::string(std::to_string(line).size(), ' ') << " | "
           << std::string(col - 1, ' ') << "^";
        throw SceneError(os.str());
    }
}

std::string JsonContext::where(const std::string& pointer, bool at_key) const {
    // The pointer -> offset maps cost several times the text's size, and only messages need
    // them: they are built for the first message.
    if (!scanned_) {
        OffsetScanner(text_, offsets_, key_offsets_).run();
        scanned_ = true;
    }
    std::string p = pointer;
    for (;;) {
        const size_t* off = nullptr;
        if (at_key && p == pointer) {
            auto k = key_offsets_.find(p);
            if (k != key_offsets_.end()) off = &k->second;
        }
        if (!off) {
            auto it = offsets_.find(p);
            if (it != offsets_.end()) off = &it->second;
        }
        if (off) {
            size_t line, col, ls;
            line_col(text_, *off, line, col, ls);
            return file_ + ":" + std::to_string(line) + ":" + std::to_string(col) + ": " +
                   (pointer.empty() ? "/" : pointer);
        }
        if (p.empty()) break;
        p = p.substr(0, p.rfind('/'));
    }
    return file_ + ": " + (pointer.empty() ? "/" : pointer);
}

void JsonContext::error(const std::string& pointer, const std::string& what, bool at_key) {
    errors_.push_back(where(pointer, at_key) + ": " + what);
}

void JsonContext::warning(const std::string& pointer, const std::string& what) {
    warnings_.push_back(where(pointer) + ": warning: " + what);
}

void JsonContext::throw_if_errors() const {
    if (errors_.empty()) return;
    std::string msg;
    for (size_t i = 0; i < errors_.size(); ++i) msg += (i ? "\n" : "") + errors_[i];
    if (errors_.size() > 1) msg += "\n" + std::to_string(errors_.size()) + " errors in " + file_;
    throw SceneError(msg);
}

namespace {
std::string format_bound(double x) {
    std::ostringstream s;
    s.precision(12);
    s << x;
    return s.str();
}
}  // namespace

std::string Range::describe() const {
    std::ostringstream os;
    os << (integer ? "an integer" : "a number");
    const bool has_min = states_min(), has_max = states_max();
    if (has_min && has_max && !min_open && !max_open)
        os << " in [" << format_bound(min) << ", " << format_bound(max) << "]";
    else {
        if (has_min) os << (min_open ? " > " : " >= ") << format_bound(min);
        if (has_min && has_max) os << " and";
        if (has_max) os << (max_open ? " < " : " <= ") << format_bound(max);
    }
    return os.str();
}

std::string Range::describe_failed(double x) const {
    std::string want = describe();
    double unsaid = 0.0;  // the magnitude of the unsaid bound x is past, if any
    if (std::isfinite(x) && x > max && !states_max()) unsaid = max;
    if (std::isfinite(x) && x < min && !states_min()) unsaid = -min;
    if (unsaid > 0.0) {
        const bool bare = !integer && !states_min() && !states_max();  // describe() says "a number"
        want +=
            std::string(bare ? " of" : ", and of") + " magnitude at most " + format_bound(unsaid);
    }
    return want;
}

std::string json_kind(const Json& v) {
    switch (v.type()) {
        case Json::value_t::null:
            return "null";
        case Json::value_t::object:
            return "an object";
        case Json::value_t::array:
            return "an array of " + std::to_string(v.size());
        case Json::value_t::string:
            return "the string " + v.dump();
        case Json::value_t::boolean:
            return v.dump();
        case Json::value_t::number_integer:
        case Json::value_t::number_unsigned:
        case Json::value_t::number_float:
            return v.dump();
        default:
            return "a " + std::string(v.type_name());
    }
}

double read_number(JsonContext& ctx, const Json& v, const std::string& p, double def,
                   const Range& r) {
    if (!v.is_number()) {
        ctx.error(p, "expected " + r.describe() + ", found " + json_kind(v));
        return def;
    }
    double x = v.get<double>();
    bool bad = !std::isfinite(x) || (r.min_open ? x <= r.min : x < r.min) ||
               (r.max_open ? x >= r.max : x > r.max) || (r.integer && x != std::floor(x));
    if (bad) {
        ctx.error(p, "expected " + r.describe_failed(x) + ", found " +
                         (std::isfinite(x) ? v.dump() : std::string("a non-finite number")));
        return def;
    }
    return x;
}

Vec3 read_vec3(JsonContext& ctx, const Json& v, const std::string& p, Vec3 def, const Range& r) {
    if (!v.is_array() || v.size() != 3) {
        std::string each = r.describe();
        ctx.error(p, "expected an array of 3 numbers" +
                         (each == "a number" ? std::string() : " (each " + each + ")") +
                         ", found " + json_kind(v));
        return def;
    }
    Vec3 out;
    size_t before = ctx.error_count();
    for (int i = 0; i < 3; ++i)
        out[i] = float(read_number(ctx, v[size_t(i)], p + "/" + std::to_string(i), def[i], r));
    return ctx.error_count() == before ? out : def;
}

ObjectReader::ObjectReader(JsonContext& c, const Json& value, std::string pointer)
    : ctx(c), pointer_(std::move(pointer)) {
    if (value.is_object())
        obj_ = &value;
    else
        ctx.error(pointer_, "expected an object, found " + json_kind(value));
}

std::string ObjectReader::ptr(const std::string& key) const {
    return pointer_ + "/" + escape_pointer_token(key);
}

bool ObjectReader::has(const std::string& key) {
    known_.insert(key);
    return obj_ && obj_->contains(key);
}

const Json* ObjectReader::get(const std::string& key) {
    known_.insert(key);
    if (!obj_) return nullptr;
    auto it = obj_->find(key);
    return it == obj_->end() ? nullptr : &*it;
}

double ObjectReader::number(const std::string& key, double def, const Range& r, bool required) {
    const Json* v = get(key);
    if (!v) {
        if (required && obj_)
            ctx.error(pointer_, "missing required key \"" + key + "\" (" + r.describe() + ")");
        return def;
    }
    return read_number(ctx, *v, ptr(key), def, r);
}

bool ObjectReader::boolean(const std::string& key, bool def) {
    const Json* v = get(key);
    if (!v) return def;
    if (!v->is_boolean()) {
        ctx.error(ptr(key), "expected true or false, found " + json_kind(*v));
        return def;
    }
    return v->get<bool>();
}

std::string ObjectReader::string(const std::string& key, const std::optional<std::string>& def) {
    const Json* v = get(key);
    if (!v) {
        if (!def && obj_) ctx.error(pointer_, "missing required key \"" + key + "\" (a string)");
        return def.value_or("");
    }
    if (!v->is_string()) {
        ctx.error(ptr(key), "expected a string, found " + json_kind(*v));
        return def.value_or("");
    }
    return v->get<std::string>();
}

static std::string join_quoted(const std::vector<std::string>& xs) {
    std::string s;
    for (size_t i = 0; i < xs.size(); ++i) s += (i ? ", \"" : "\"") + xs[i] + "\"";
    return s;
}

std::string ObjectReader::choice(const std::string& key, const std::vector<std::string>& choices,
                                 const std::optional<std::string>& def) {
    const Json* v = get(key);
    if (!v) {
        if (!def && obj_)
            ctx.error(pointer_,
                      "missing required key \"" + key + "\" (one of " + join_quoted(choices) + ")");
        return def.value_or("");
    }
    if (v->is_string()) {
        std::string s = v->get<std::string>();
        for (const auto& c : choices)
            if (c == s) return s;
        std::string hint = closest_match(s, choices);
        ctx.error(ptr(key), "unknown " + key + " \"" + s + "\"; valid: " + join_quoted(choices) +
                                (hint.empty() ? "" : " (did you mean \"" + hint + "\"?)"));
    } else {
        ctx.error(ptr(key), "expected one of " + join_quoted(choices) + ", found " + json_kind(*v));
    }
    return "";
}

Vec3 ObjectReader::vec3(const std::string& key, Vec3 def, const Range& r, bool required) {
    const Json* v = get(key);
    if (!v) {
        if (required && obj_)
            ctx.error(pointer_, "missing required key \"" + key + "\" (an array of 3 numbers)");
        return def;
    }
    return read_vec3(ctx, *v, ptr(key), def, r);
}

void ObjectReader::finish() {
    if (!obj_) return;
    std::vector<std::string> valid(known_.begin(), known_.end());
    for (auto it = obj_->begin(); it != obj_->end(); ++it) {
        if (known_.count(it.key())) continue;
        std::string hint = closest_match(it.key(), valid);
        ctx.error(ptr(it.key()),
                  "unknown key \"" + it.key() + "\"" +
                      (hint.empty() ? "" : " (did you mean \"" + hint + "\"?)") +
                      "; valid keys here: " + join_quoted(valid),
                  true);
    }
}

}  // namespace ntraycer
